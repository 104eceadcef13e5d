// Following-error supervision through the real programs: a path that the torque limits cannot
// follow is lost; gpc_offline and the launcher (five processes over loopback DDS, lockstep)
// both fault the run, exit non-zero and say so in summary.json, with the same log.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "child_process.hpp"
#include "log_compare.hpp"
#include "run_files.hpp"
#include "system_run.hpp"

namespace pgpc::it {
namespace {

constexpr int kDomain = 119;

/// The default path three times as fast: it needs about 9 times the torque, beyond the
/// laboratory robot's 12 N m.
std::string write_fast_trajectory(const TempDir& dir) {
  write_text_file(dir.file("fast.yaml"),
                  "name: fast\nstart: [0.0, 0.0, 0.0]\nsegments:\n"
                  "  - {type: line, to: [0.25, 0.0, 0.0], duration: 0.267}\n"
                  "  - {type: arc, center: [0.0, 0.0], sweep: 1.5707963, phi_to: 0.15, "
                  "duration: 0.4}\n"
                  "  - {type: line, to: [0.0, 0.0, 0.0], duration: 0.4}\n"
                  "  - {type: dwell, duration: 0.2}\n");
  return dir.file("fast.yaml");
}

TEST(Supervision, APathTheTorqueLimitsCannotFollowFaultsOfflineAndThroughTheLauncher) {
  ASSERT_EQ(missing_binaries(), "") << "not built";
  TempDir dir("supervision");
  ProcessSweeper sweeper(dir.path());
  DeployConfig deploy = load_deploy(source_path("deploy/sim.yaml"));
  deploy.trajectory = write_fast_trajectory(dir);
  const std::string file = write_deploy_file(dir.file("fast.yaml.deploy"), deploy, kDomain);

  const RunOutcome offline = run_offline(file, dir.file("offline"));
  EXPECT_EQ(offline.status.describe(), "exit code 1") << offline.output;
  EXPECT_NE(offline.output.find("FAULT: following error at sample "), std::string::npos)
      << offline.output;
  const YAML::Node summary = load_json(dir.file("offline/summary.json"));
  ASSERT_TRUE(summary) << "no summary.json";
  EXPECT_TRUE(summary["faulted"].as<bool>());
  EXPECT_EQ(summary["first_fault"].as<std::string>(), "following_error");
  EXPECT_FALSE(summary["passed"].as<bool>());
  EXPECT_GT(summary["limit_hit_samples"].as<long long>(), 0);
  report_measurement("fault_sample", summary["first_fault_sample"].as<double>(), "");

  LaunchOptions options;
  options.deploy = file;
  options.out_dir = dir.file("run");
  options.domain = kDomain;
  const RunOutcome run = run_launcher(options, dir.file("launcher.log"));
  ASSERT_FALSE(run.timed_out) << tail_lines(run.output, 40);
  EXPECT_FALSE(run.status.ok()) << "the launcher exited 0 on a lost path\n"
                                << tail_lines(run.output, 40);
  EXPECT_NE(run.output.find("gpc_controller FAULT: following error at sample "), std::string::npos)
      << tail_lines(run.output, 40);
  EXPECT_TRUE(sweeper.leftovers().empty());
  const YAML::Node launched = load_json(dir.file("run/summary.json"));
  ASSERT_TRUE(launched) << "the recorder wrote no summary.json\n" << tail_lines(run.output, 40);
  EXPECT_TRUE(launched["faulted"].as<bool>());
  EXPECT_FALSE(launched["passed"].as<bool>());
  // The fault and the safe state after it are as deterministic as the rest of a lockstep run.
  const LogComparison diff =
      compare_logs(dir.file("offline/log.csv"), dir.file("run/log.csv"), 0.0);
  EXPECT_TRUE(diff.byte_identical) << diff.describe();
}

}  // namespace
}  // namespace pgpc::it
