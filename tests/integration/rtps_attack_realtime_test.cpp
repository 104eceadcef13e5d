// No datagram stops a process (issue 12), in real time: the hostile RTPS traffic of
// support/rtps_attack.hpp during a realtime run of the stack at Ts = 0.01 s. The run must
// complete with every process exiting 0; and under attack, every process must stop cleanly
// within a few seconds of SIGTERM (a receive thread spinning on a forged HEARTBEAT held the
// reader's lock and kept Fast DDS 2.9.1 from shutting down). Deadline misses are measured and
// reported, never asserted (STYLE.md). Domains 152-153.

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "child_process.hpp"
#include "rtps_attack.hpp"
#include "run_files.hpp"
#include "system_run.hpp"

namespace pgpc::it {
namespace {

using namespace std::chrono_literals;

/// How long a process may take from SIGTERM to its exit (the launcher's grace is 5 s).
constexpr auto kStopWithin = 3s;

DeployConfig realtime_deploy() {
  DeployConfig deploy = load_deploy(source_path("deploy/sim.yaml"));
  deploy.timing = TimingMode::kRealtime;
  return deploy;
}

TEST(RealtimeUnderAttack, TheRunCompletesAndEveryProcessExitsZero) {
  ASSERT_EQ(missing_binaries(), "") << "not built";
  constexpr int kDomain = 152;
  TempDir dir("rtps_attack_realtime");
  ProcessSweeper sweeper(dir.path());
  LaunchOptions options;
  options.deploy = write_deploy_file(dir.file("deploy.yaml"), realtime_deploy(), kDomain);
  options.out_dir = dir.file("run");
  options.domain = kDomain;

  AttackPlan plan = default_attack_plan(kDomain);
  plan.rate_hz = 2000.0;
  plan.max_datagrams = 40000;
  plan.applied_log = dir.file("applied.txt");  // kept with the test's files if it fails
  RtpsAttacker attacker(plan);
  const RunOutcome run = run_launcher(options, dir.file("launcher.log"));
  attacker.stop();
  std::printf("%s", attacker.describe().c_str());
  const AttackCounts sent = attacker.counts();
  for (std::size_t k = 0; k < kAttackKindCount; ++k) {
    const std::string kind = to_string(static_cast<AttackKind>(k));
    report_measurement(kind + "_attempts", static_cast<double>(sent.sent[k]), "datagrams");
    report_measurement(kind + "_applied", static_cast<double>(sent.sent[k] - sent.refused[k]),
                       "datagrams");
  }

  ASSERT_FALSE(run.timed_out) << tail_lines(run.output, 40);
  EXPECT_TRUE(run.status.ok()) << "deploy/launch: " << run.status.describe() << "\n"
                               << tail_lines(run.output, 40);
  EXPECT_TRUE(sweeper.leftovers().empty()) << ::testing::PrintToString(sweeper.leftovers());
  const YAML::Node run_json = load_json(dir.file("run/run.json"));
  ASSERT_TRUE(run_json) << tail_lines(run.output, 40);
  int crashed = 0;
  for (const std::string& name : sim_component_names()) {
    const YAML::Node code = run_json["exit_codes"][name];
    const bool clean = code && code.as<int>(-1) == 0;
    EXPECT_TRUE(clean) << name;
    crashed += clean ? 0 : 1;
  }
  report_measurement("crashed", crashed, "processes");
  const auto rows = number_at(run_json, "rows");
  const auto misses = number_at(run_json, "deadline_misses");
  ASSERT_TRUE(rows.has_value());
  report_measurement("rows", *rows, "samples");
  report_measurement("lost", 571.0 - *rows, "samples");
  if (misses) report_measurement("deadline_misses", *misses, "");
  EXPECT_EQ(*rows, 571.0) << "the run did not record every sample";
  EXPECT_TRUE(run_json["completed"].as<bool>(false));

  EXPECT_GE(sent.live_prefixes, 5u);
  const ComponentRtpsCounts drops =
      read_component_rtps_counts(dir.file("run"), sim_component_names());
  report_measurement("validator_dropped", static_cast<double>(drops.dropped), "datagrams");
  for (const auto& [reason, n] : drops.dropped_by_reason) {
    report_measurement("validator_dropped_" + reason, static_cast<double>(n), "datagrams");
  }
  EXPECT_GT(drops.reason("bad_statistics_submessage"), 0u);
  EXPECT_GT(drops.reason("bad_heartbeat"), 0u);
}

/// True once `log` holds "] ready" (the component reached READY).
bool says_ready(const std::string& log) {
  return read_text_file(log).find("] ready") != std::string::npos;
}

TEST(RealtimeUnderAttack, EveryProcessStopsWithinSecondsOfSigterm) {
  ASSERT_EQ(missing_binaries(), "") << "not built";
  constexpr int kDomain = 153;
  TempDir dir("rtps_attack_sigterm");
  ProcessSweeper sweeper(dir.path());
  const std::string deploy = write_deploy_file(dir.file("deploy.yaml"), realtime_deploy(), kDomain);
  const std::string out = dir.file("run");
  std::filesystem::create_directories(out);

  AttackPlan plan = default_attack_plan(kDomain);
  plan.rate_hz = 2000.0;
  plan.max_datagrams = 60000;
  RtpsAttacker attacker(plan);

  std::vector<std::unique_ptr<ChildProcess>> processes;
  for (const std::string& name : sim_component_names()) {
    const std::string log = dir.file(name + ".log");
    processes.push_back(
        std::make_unique<ChildProcess>(component_command(name, deploy, kDomain, out), log, log));
  }
  // Under attack from the start; SIGTERM one second into the run (5.7 s long).
  const auto ready_by = std::chrono::steady_clock::now() + 40s;
  for (const std::string& name : sim_component_names()) {
    while (!says_ready(dir.file(name + ".log")) && std::chrono::steady_clock::now() < ready_by) {
      std::this_thread::sleep_for(50ms);
    }
    ASSERT_TRUE(says_ready(dir.file(name + ".log")))
        << name << " not ready:\n"
        << tail_lines(read_text_file(dir.file(name + ".log")), 20);
  }
  std::this_thread::sleep_for(1s);

  const auto signalled = std::chrono::steady_clock::now();
  for (auto& p : processes) p->signal_group(SIGTERM);
  double slowest_s = 0.0;
  int crashed = 0;
  for (std::size_t i = 0; i < processes.size(); ++i) {
    const std::string& name = sim_component_names()[i];
    const auto status =
        processes[i]->wait_for(std::chrono::duration_cast<std::chrono::milliseconds>(
            kStopWithin - (std::chrono::steady_clock::now() - signalled)));
    const double stop_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - signalled).count();
    slowest_s = std::max(slowest_s, stop_s);
    EXPECT_TRUE(status.has_value()) << name << " still running " << stop_s << " s after SIGTERM\n"
                                    << tail_lines(read_text_file(dir.file(name + ".log")), 20);
    const bool clean = status && status->ok();
    EXPECT_TRUE(!status || clean) << name << ": " << status->describe() << "\n"
                                  << tail_lines(read_text_file(dir.file(name + ".log")), 20);
    crashed += clean ? 0 : 1;
  }
  attacker.stop();
  std::printf("%s", attacker.describe().c_str());
  report_measurement("slowest_stop_after_sigterm_s", slowest_s, "s");
  report_measurement("crashed", crashed, "processes");
  const AttackCounts sent = attacker.counts();
  report_measurement("attack_datagrams", static_cast<double>(sent.total_sent()), "datagrams");
  EXPECT_GE(sent.live_prefixes, 5u);
}

}  // namespace
}  // namespace pgpc::it
