// The loop processes allocate nothing of their own per sample: the planner, the controller, the
// allocator and the plant, as the launcher runs them, over DDS with security on and off, in
// lockstep and in realtime. They are the allocation-counting build of the same sources
// (bin/counted/, run/loop_pass.hpp): each reports the allocations inside its loop passes after
// warm-up, its own code's and those inside Fast DDS's calls. The project's must be zero; Fast DDS's
// are reported per sample (a reliable DataWriter::write allocates in its history code, and DDS
// Security's AES-GCM transform makes a cipher context for every encode). Domains 128 to 131.

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "child_process.hpp"
#include "run_files.hpp"
#include "system_run.hpp"

namespace pgpc::it {
namespace {

constexpr const char* kLoopProcesses[] = {"trajectory_planner", "gpc_controller", "drive_allocator",
                                          "plant_simulator"};

void expect_no_own_allocations(TimingMode timing, bool security, int domain) {
  const std::string mode = std::string(to_string(timing)) + (security ? "" : "_insecure");
  SCOPED_TRACE(mode);
  TempDir dir("loop_allocation_" + mode);
  ProcessSweeper sweeper(dir.path());
  DeployConfig deploy = load_deploy(source_path("tests/deploy/small_sim.yaml"));
  deploy.timing = timing;
  deploy.security.enabled = security;
  LaunchOptions options;
  options.deploy = write_deploy_file(dir.file("deploy.yaml"), deploy, domain);
  options.domain = domain;
  options.bin = bin_dir() + "/counted";
  // What is judged is the per-sample path of a run that completed. A realtime run on a loaded
  // machine can trip a watchdog, and a fault (its message, the safe state) may allocate: such a
  // run is reported and run again, up to three times; lockstep must complete the first time.
  const int attempts = timing == TimingMode::kLockstep ? 1 : 3;
  std::string run_dir;
  for (int attempt = 1; attempt <= attempts && run_dir.empty(); ++attempt) {
    options.out_dir = dir.file("run" + std::to_string(attempt));
    const RunOutcome run = run_launcher(options, options.out_dir + ".log");
    ASSERT_FALSE(run.timed_out) << tail_lines(run.output, 40);
    if (run.status.ok()) {
      run_dir = options.out_dir;
    } else {
      std::printf("[ DISTURBED ] attempt %d: %s\n%s\n", attempt, run.status.describe().c_str(),
                  tail_lines(run.output, 10).c_str());
    }
  }
  ASSERT_FALSE(run_dir.empty()) << "no run of " << attempts << " completed";
  for (const char* name : kLoopProcesses) {
    SCOPED_TRACE(name);
    const YAML::Node stats = load_json(run_dir + "/" + name + ".json");
    ASSERT_TRUE(stats) << "no " << name << ".json in " << run_dir;
    const auto own = number_at(stats, "loop_allocations.own");
    const auto fastdds = number_at(stats, "loop_allocations.fastdds");
    const auto samples = number_at(stats, "samples");
    ASSERT_TRUE(own && fastdds && samples) << name << ".json has no loop_allocations: not the "
                                           << "counting build";
    ASSERT_GT(*samples, 100.0);
    EXPECT_EQ(*own, 0.0) << name << " allocated " << *own << " times in its own loop code";
    // The counter saw the passes: a reliable or a secure write allocates inside Fast DDS every
    // sample, so zero there would mean the passes or the counter were never reached. (Realtime
    // with security off is best-effort over data sharing: there Fast DDS may allocate nothing.)
    if (security || timing == TimingMode::kLockstep) {
      EXPECT_GT(*fastdds, 0.0) << name << ": nothing counted inside Fast DDS's calls either";
    }
    const std::string key = mode + "_" + name;
    report_measurement(key + "_own_allocations", *own, "");
    report_measurement(key + "_fastdds_allocations_per_sample", *fastdds / *samples, "");
  }
  EXPECT_TRUE(sweeper.leftovers().empty()) << ::testing::PrintToString(sweeper.leftovers());
}

TEST(LoopAllocation, TheLoopProcessesAllocateNothingOfTheirOwnPerSampleInLockstep) {
  ASSERT_EQ(missing_binaries(), "") << "not built";
  expect_no_own_allocations(TimingMode::kLockstep, true, 128);
}

TEST(LoopAllocation, TheLoopProcessesAllocateNothingOfTheirOwnPerSampleWithSecurityOff) {
  ASSERT_EQ(missing_binaries(), "") << "not built";
  expect_no_own_allocations(TimingMode::kLockstep, false, 130);
}

TEST(LoopAllocation, TheLoopProcessesAllocateNothingOfTheirOwnPerSampleInRealtime) {
  ASSERT_EQ(missing_binaries(), "") << "not built";
  expect_no_own_allocations(TimingMode::kRealtime, true, 129);
}

TEST(LoopAllocation, TheLoopProcessesAllocateNothingOfTheirOwnPerSampleInRealtimeWithSecurityOff) {
  ASSERT_EQ(missing_binaries(), "") << "not built";
  expect_no_own_allocations(TimingMode::kRealtime, false, 131);
}

}  // namespace
}  // namespace pgpc::it
