// The distributed loop in real time at Ts = 0.01 s (deploy/sim.yaml with timing: realtime):
// it must track about as well as the lockstep run. Deadline misses and the loop latency are
// measured and reported, never asserted (STYLE.md: timing is measured, not asserted).

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "child_process.hpp"
#include "run/realtime.hpp"
#include "run_files.hpp"
#include "system_run.hpp"

namespace pgpc::it {
namespace {

constexpr int kDomain = 113;

TEST(RealtimeLaunch, TracksWithinTwiceTheLockstepErrorAtTenMilliseconds) {
  ASSERT_EQ(missing_binaries(), "") << "not built";
  TempDir dir("realtime");
  ProcessSweeper sweeper(dir.path());

  // The lockstep figure: gpc_offline on the unchanged deploy file (the lockstep tests show the
  // DDS lockstep run equals it).
  const RunOutcome offline =
      run_offline(source_path("tests/deploy/small_sim.yaml"), dir.file("offline"));
  ASSERT_TRUE(offline.status.ok()) << offline.output;
  const auto lockstep_error =
      number_at(load_json(dir.file("offline/summary.json")), "max_tracking_error_m");
  ASSERT_TRUE(lockstep_error.has_value());

  DeployConfig deploy = load_deploy(source_path("tests/deploy/small_sim.yaml"));
  deploy.timing = TimingMode::kRealtime;
  // The clock owner pinned to the last CPU, the others left to the scheduler.
  const std::vector<int> all_cpus = this_thread_cpus();
  deploy.realtime.process_cpus = {{"plant", {all_cpus.back()}}};

  // A deadline miss is the machine's doing (this shared VM stalls for tens of milliseconds now
  // and then), not the controller's: one held command costs about a micrometre against the
  // 17.5 nm lockstep figure. So the bound is judged on a run without misses; a disturbed run is
  // reported and repeated, up to three runs. The bound itself is never relaxed, and the test
  // fails if a miss-free run breaks it, or if no run is free of misses.
  constexpr int kAttempts = 3;
  bool judged = false;
  for (int attempt = 1; attempt <= kAttempts && !judged; ++attempt) {
    SCOPED_TRACE("attempt " + std::to_string(attempt));
    const std::string tag = "run" + std::to_string(attempt);
    LaunchOptions options;
    options.deploy = write_deploy_file(dir.file(tag + ".yaml"), deploy, kDomain);
    options.out_dir = dir.file(tag);
    options.domain = kDomain;
    const RunOutcome run = run_launcher(options, dir.file(tag + ".log"));
    report_measurement("launcher_wall_s", run.wall_s, "s");
    ASSERT_FALSE(run.timed_out) << tail_lines(run.output, 40);
    EXPECT_TRUE(sweeper.leftovers().empty()) << ::testing::PrintToString(sweeper.leftovers());

    const YAML::Node run_json = load_json(dir.file(tag + "/run.json"));
    ASSERT_TRUE(run_json) << "no or unreadable " << tag << "/run.json\n"
                          << tail_lines(run.output, 40);
    const auto misses = number_at(run_json, "deadline_misses");
    ASSERT_TRUE(misses.has_value()) << "run.json has no deadline_misses";
    report_measurement("deadline_misses", *misses, "");
    const YAML::Node latency = json_at(run_json, "loop_latency");
    for (const char* key : {"p50_us", "p99_us", "max_us"}) {
      if (const auto v = number_at(latency, key)) {
        report_measurement(std::string("loop_latency_") + key, *v, "us");
      } else {
        ADD_FAILURE() << "run.json has no loop_latency." << key;
      }
    }
    const auto error = number_at(run_json, "summary.max_tracking_error_m");
    if (error) report_measurement("realtime_max_tracking_error", *error, "m");
    if (*misses > 0.0) {
      std::printf("[ DISTURBED ] attempt %d: %g deadline misses (error %g m): run again\n", attempt,
                  *misses, error.value_or(-1.0));
      continue;
    }
    // Realtime hygiene as the stats files report it: the plant on its CPU, the
    // controller's free; SCHED_FIFO and the memory lock where this process may (root).
    const YAML::Node plant_rt =
        json_at(load_json(dir.file(tag + "/plant_simulator.json")), "realtime");
    const YAML::Node controller_rt =
        json_at(load_json(dir.file(tag + "/gpc_controller.json")), "realtime");
    ASSERT_TRUE(plant_rt && controller_rt) << "no realtime entry in the stats files";
    EXPECT_EQ(plant_rt["loop_cpus"].as<std::vector<int>>(), std::vector<int>{all_cpus.back()});
    EXPECT_EQ(controller_rt["loop_cpus"].as<std::vector<int>>(), all_cpus);
    if (::geteuid() == 0) {
      EXPECT_EQ(plant_rt["fifo_priority"].as<int>(), deploy.realtime.priority);
      EXPECT_TRUE(plant_rt["memory_locked"].as<bool>());
    }
    if (const auto rss = number_at(plant_rt, "vm_rss_kb")) {
      report_measurement("plant_vm_rss", *rss, "kB");
    }
    // A miss-free run: it must have completed, and track within twice the lockstep error.
    judged = true;
    EXPECT_TRUE(run.status.ok()) << "deploy/launch: " << run.status.describe() << "\n"
                                 << tail_lines(run.output, 40);
    ASSERT_TRUE(error.has_value()) << "run.json has no summary.max_tracking_error_m";
    report_measurement("lockstep_max_tracking_error", *lockstep_error, "m");
    EXPECT_LE(*error, 2.0 * *lockstep_error)
        << "realtime max tracking error " << *error << " m vs lockstep " << *lockstep_error
        << " m without a deadline miss";
  }
  EXPECT_TRUE(judged) << "every one of " << kAttempts
                      << " realtime runs missed deadlines: the machine is too loaded to judge";
}

}  // namespace
}  // namespace pgpc::it
