#include "lockstep_check.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <optional>
#include <string>

#include "child_process.hpp"
#include "log_compare.hpp"
#include "rtps_attack.hpp"
#include "run_files.hpp"
#include "system_run.hpp"

namespace pgpc::it {
namespace {

constexpr double kPoseTolerance_m = 1e-9;
constexpr double kTorqueTolerance_Nm = 1e-9;

}  // namespace

void PrintTo(const PaperCase& c, std::ostream* os) {
  *os << c.deploy << (c.security_off ? " with security off" : "")
      << (c.fifo_priority > 0 ? " at SCHED_FIFO " + std::to_string(c.fifo_priority) : "")
      << " on domain " << c.domain;
}

void expect_lockstep_reproduces_offline(const PaperCase& c) {
  ASSERT_EQ(missing_binaries(), "") << "not built";
  TempDir dir(std::string("lockstep_") + c.name);
  ProcessSweeper sweeper(dir.path());
  std::string deploy = source_path(c.deploy);
  if (c.security_off || c.fifo_priority > 0) {
    DeployConfig changed = load_deploy(deploy);
    if (c.security_off) changed.security.enabled = false;
    changed.lockstep.priority = c.fifo_priority;
    deploy = write_deploy_file(dir.file("changed.yaml"), changed, c.domain);
  }

  const RunOutcome offline = run_offline(deploy, dir.file("offline"));
  ASSERT_TRUE(offline.status.ok()) << "gpc_offline: " << offline.status.describe() << "\n"
                                   << offline.output;

  LaunchOptions options;
  options.deploy = deploy;
  options.out_dir = dir.file("run");
  options.domain = c.domain;
  const RunOutcome run = run_launcher(options, dir.file("launcher.log"));
  report_measurement("launcher_wall_s", run.wall_s, "s");
  ASSERT_FALSE(run.timed_out) << "the launcher did not finish in " << options.wait.count()
                              << " s:\n"
                              << tail_lines(run.output, 40);
  EXPECT_TRUE(run.status.ok()) << "deploy/launch: " << run.status.describe() << "\n"
                               << tail_lines(run.output, 40);
  EXPECT_TRUE(sweeper.leftovers().empty()) << "processes left after the launcher exited: "
                                           << ::testing::PrintToString(sweeper.leftovers());

  const std::string log = dir.file("run/log.csv");
  ASSERT_TRUE(std::filesystem::is_regular_file(log)) << "no " << log << "\n"
                                                     << tail_lines(run.output, 40);
  const LogComparison diff = compare_logs(dir.file("offline/log.csv"), log, kPoseTolerance_m);
  report_measurement("samples", static_cast<double>(diff.rows_candidate), "");
  report_measurement("max_true_pose_diff", diff.max_true_pose, "m");
  report_measurement("max_torque_diff", diff.max_torque, "N m");
  report_measurement("max_any_field_diff", diff.max_any(), "");
  report_measurement("log_csv_byte_identical", diff.byte_identical ? "yes" : "no");

  EXPECT_EQ(diff.rows_candidate, diff.rows_reference) << diff.describe();
  EXPECT_EQ(diff.k_mismatches, 0u) << diff.describe();
  EXPECT_LE(diff.max_true_pose, kPoseTolerance_m) << diff.describe();
  EXPECT_LE(diff.max_torque, kTorqueTolerance_Nm) << diff.describe();
  // Every other column too (reference, estimate, FM, sqrt_J): the same core calls, the same
  // inputs, doubles that cross CDR exactly.
  EXPECT_LE(diff.max_any(), kPoseTolerance_m) << diff.describe();
  EXPECT_EQ(diff.status_mismatches, 0u) << diff.describe();
  // The contract's stronger promise: the recorder writes the same bytes as gpc_offline.
  EXPECT_TRUE(diff.byte_identical)
      << "run/log.csv is not byte-identical to offline/log.csv; " << diff.describe();
  EXPECT_EQ(read_text_file(dir.file("run/summary.json")),
            read_text_file(dir.file("offline/summary.json")))
      << "run/summary.json differs from gpc_offline's";

  // run.json: the launcher's account of the run.
  const YAML::Node run_json = load_json(dir.file("run/run.json"));
  ASSERT_TRUE(run_json) << "no or unreadable " << dir.file("run/run.json");
  // Its own count of the rows recorded, and the summary's samples: each by its exact key.
  const auto rows = number_at(run_json, "rows");
  ASSERT_TRUE(rows.has_value()) << "run.json has no rows";
  EXPECT_EQ(static_cast<std::size_t>(*rows), diff.rows_reference);
  const auto samples = number_at(run_json, "summary.samples");
  ASSERT_TRUE(samples.has_value()) << "run.json has no summary.samples";
  EXPECT_EQ(static_cast<std::size_t>(*samples), diff.rows_reference);

  // Each process's stats:
  // - under security every process derived its session keys from the cache
  //   (dds/crypto_cache.hpp): libfastrtps's calls were bound to it, and the loop above
  //   decrypted with what it gave;
  // - at SCHED_FIFO every process says it ran at that priority, the recorder too (the caller
  //   skips where SCHED_FIFO is refused).
  for (const std::string& name : sim_component_names()) {
    const YAML::Node stats = load_json(dir.file("run/" + name + ".json"));
    ASSERT_TRUE(stats) << "no or unreadable stats of " << name;
    const std::optional<double> hits = number_at(stats, "crypto_cache.hits");
    if (c.security_off) {
      EXPECT_FALSE(hits.has_value()) << name << " reports a crypto cache with security off";
    } else {
      const std::optional<double> misses = number_at(stats, "crypto_cache.misses");
      ASSERT_TRUE(hits.has_value() && misses.has_value()) << name << ": no crypto_cache";
      EXPECT_GT(*misses, 0.0) << name;
      EXPECT_GT(*hits, 10.0 * *misses) << name << ": the session keys were not cached";
    }
    if (c.fifo_priority > 0) {
      EXPECT_EQ(number_at(stats, "lockstep.fifo_priority"), std::optional<double>(c.fifo_priority))
          << name;
    }
  }
}

}  // namespace pgpc::it
