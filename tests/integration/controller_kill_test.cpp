// SIGKILL to gpc_controller in the middle of a realtime run: the plant's watchdog must put the
// drives to zero torque within command_timeout + one sample and report FAULT; the launcher must
// notice, stop the rest, exit non-zero naming gpc_controller, and leave no process behind.
//
// How zero torque is seen: the plant applies zero torque from the sample at which its watchdog
// trips, and it publishes FAULT on pgpc/status right then (plant_simulator.cpp trip_watchdog,
// then step(zero)). The test listens on pgpc/status and pgpc/drive_command itself (pgpc_dds):
// the FAULT's stamp_ns (CLOCK_MONOTONIC, the same clock as the test's kill time on this host)
// minus the later of the kill time and the last DriveCommand's stamp is the time to zero torque.
// The plant's own stats (watchdog_after_s, watchdog_sample vs last_command_sample) are a second,
// independent account of the same moment.

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "child_process.hpp"
#include "dds/clock.hpp"
#include "dds/participant.hpp"
#include "dds/reader.hpp"
#include "dds/topics.hpp"
#include "run_files.hpp"
#include "system_run.hpp"

namespace pgpc::it {
namespace {

using namespace std::chrono_literals;

constexpr int kDomain = 114;

/// What the test sees on pgpc/status and pgpc/drive_command, from two reader threads.
class LoopObserver {
 public:
  /// Joins the run's secure domain with the recorder's identity (which may read every topic).
  LoopObserver(int domain, const std::string& security_dir)
      : participant_([domain, &security_dir] {
          dds::ParticipantOptions o;
          o.domain_id = static_cast<std::uint32_t>(domain);
          o.qos_file = PGPC_QOS_FILE;
          o.transport = dds::Transport::kShm;
          o.name = "controller_kill_test";
          o.security = dds::security_files(security_dir, "recorder");
          return o;
        }()),
        statuses_(participant_, dds::TopicTraits<ComponentStatus>::kReaderProfile, "*"),
        commands_(participant_,
                  dds::TopicTraits<DriveCommand>::profile(TimingMode::kRealtime).reader) {
    status_thread_ = std::thread([this] { watch_statuses(); });
    command_thread_ = std::thread([this] { watch_commands(); });
  }
  ~LoopObserver() {
    stop_ = true;
    status_thread_.join();
    command_thread_.join();
  }
  LoopObserver(const LoopObserver&) = delete;
  LoopObserver& operator=(const LoopObserver&) = delete;

  /// Waits until `name` reported `state` in a status stamped after `after_ns`; its status
  /// then, or nullopt on timeout.
  std::optional<ComponentStatus> wait_for_state(const std::string& name, ComponentState state,
                                                std::chrono::milliseconds timeout,
                                                std::int64_t after_ns = 0) {
    std::unique_lock<std::mutex> lock(mutex_);
    std::optional<ComponentStatus> found;
    changed_.wait_for(lock, timeout, [&] {
      for (const ComponentStatus& s : history_) {
        if (s.name().to_string() == name && s.state() == state && s.stamp_ns() > after_ns) {
          found = s;
          return true;
        }
      }
      return false;
    });
    return found;
  }

  /// stamp_ns and sample of the newest DriveCommand seen (0, 0 if none).
  std::pair<std::int64_t, std::uint64_t> last_command() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return {last_command_stamp_ns_, last_command_sample_};
  }
  std::uint64_t commands_seen() const { return commands_seen_.load(); }

 private:
  void watch_statuses() {
    ComponentStatus status = dds::make_sample<ComponentStatus>();
    while (!stop_) {
      if (statuses_.wait(50ms) != dds::WaitResult::kReady) continue;
      while (statuses_.take(status) == dds::TakeResult::kSample) {
        std::lock_guard<std::mutex> lock(mutex_);
        history_.push_back(status);
        changed_.notify_all();
      }
    }
  }
  void watch_commands() {
    DriveCommand command = dds::make_sample<DriveCommand>();
    while (!stop_) {
      if (commands_.wait(50ms) != dds::WaitResult::kReady) continue;
      while (commands_.take(command) == dds::TakeResult::kSample) {
        std::lock_guard<std::mutex> lock(mutex_);
        last_command_stamp_ns_ = std::max(last_command_stamp_ns_, command.stamp_ns());
        last_command_sample_ = std::max(last_command_sample_, command.sample());
        ++commands_seen_;
      }
    }
  }

  dds::Participant participant_;
  dds::Reader<ComponentStatus> statuses_;
  dds::Reader<DriveCommand> commands_;
  std::atomic<bool> stop_{false};
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<ComponentStatus> history_;
  std::int64_t last_command_stamp_ns_ = 0;
  std::uint64_t last_command_sample_ = 0;
  std::atomic<std::uint64_t> commands_seen_{0};
  std::thread status_thread_;
  std::thread command_thread_;
};

TEST(ControllerKill, PlantGoesToZeroTorqueAndTheLauncherNamesTheDeadController) {
  ASSERT_EQ(missing_binaries(), "") << "not built";
  TempDir dir("controller_kill");
  ProcessSweeper sweeper(dir.path());

  DeployConfig deploy = load_deploy(source_path("tests/deploy/small_sim.yaml"));
  deploy.timing = TimingMode::kRealtime;
  const double Ts = deploy.Ts;
  const double command_timeout = deploy.command_timeout;
  const double limit_s = command_timeout + Ts;
  LaunchOptions options;
  options.deploy = write_deploy_file(dir.file("realtime.yaml"), deploy, kDomain);
  options.out_dir = dir.file("run");
  options.domain = kDomain;

  const std::set<std::string> shm_before = data_sharing_files();
  std::optional<LoopObserver> watching;
  watching.emplace(kDomain, deploy.security.dir);
  LoopObserver& observer = *watching;
  auto launcher = start_launcher(options, dir.file("launcher.log"));
  const auto running = observer.wait_for_state("plant_simulator", STATE_RUNNING, 60s);
  ASSERT_TRUE(running.has_value()) << "the plant never reported RUNNING\n"
                                   << tail_lines(read_text_file(dir.file("launcher.log")), 40);
  std::this_thread::sleep_for(1s);

  pid_t controller = -1;
  for (const pid_t pid : processes_with_token(dir.path())) {
    if (process_name(pid) == "gpc_controller") {
      ASSERT_EQ(controller, -1) << "two gpc_controller processes";
      controller = pid;
    }
  }
  ASSERT_GT(controller, 0) << "no gpc_controller process with " << dir.path()
                           << " in its command line";
  ASSERT_GT(observer.commands_seen(), 0u) << "no DriveCommand before the kill";
  // The premise: the loop ran cleanly up to the kill. A watchdog trip before it means the
  // machine could not keep the loop in real time (see the plant's deadline misses). Only the
  // statuses since the plant reported RUNNING count: a start attempt that faulted before
  // anything moved (a stalled DDS Security handshake; the launcher starts the run again,
  // deploy/README.md) is not this run.
  if (const auto early =
          observer.wait_for_state("plant_simulator", STATE_FAULT, 0ms, running->stamp_ns())) {
    FAIL() << "the plant was in FAULT before the controller was killed, "
           << static_cast<double>(dds::monotonic_ns() - early->stamp_ns()) * 1e-6
           << " ms before: " << early->fault().to_string() << " (deadline misses so far "
           << early->deadline_misses() << " of " << early->samples() << " samples)";
  }
  const std::int64_t kill_ns = dds::monotonic_ns();
  ASSERT_EQ(::kill(controller, SIGKILL), 0);

  const auto fault =
      observer.wait_for_state("plant_simulator", STATE_FAULT, 5s, running->stamp_ns());
  const auto launcher_status = launcher->wait_for(30s);
  const auto [last_command_ns, last_command_sample] = observer.last_command();
  const std::string output = read_text_file(dir.file("launcher.log"));
  watching.reset();  // the test's own participant goes before the shared-memory check

  // The plant: FAULT, and zero torque within command_timeout + Ts of the last command.
  ASSERT_TRUE(fault.has_value()) << "the plant never reported FAULT after the kill\n"
                                 << tail_lines(output, 40);
  report_measurement("plant_fault_text", fault->fault().to_string());
  EXPECT_NE(fault->fault().to_string().find("watchdog"), std::string::npos)
      << fault->fault().to_string();
  const std::int64_t silence_from_ns = std::max(kill_ns, last_command_ns);
  const double kill_to_zero_s = static_cast<double>(fault->stamp_ns() - kill_ns) * 1e-9;
  const double silence_to_zero_s = static_cast<double>(fault->stamp_ns() - silence_from_ns) * 1e-9;
  report_measurement("kill_to_zero_torque", kill_to_zero_s * 1e3, "ms");
  report_measurement("last_command_to_zero_torque",
                     static_cast<double>(fault->stamp_ns() - last_command_ns) * 1e-6, "ms");
  report_measurement("limit_command_timeout_plus_Ts", limit_s * 1e3, "ms");
  EXPECT_LE(silence_to_zero_s, limit_s)
      << "zero torque " << silence_to_zero_s * 1e3 << " ms after the commands stopped";
  EXPECT_GE(kill_to_zero_s, command_timeout - Ts)
      << "the watchdog tripped before command_timeout passed";

  // The launcher: stops the rest, exits non-zero and names the dead process.
  ASSERT_TRUE(launcher_status.has_value()) << "the launcher did not exit within 30 s of the kill";
  EXPECT_FALSE(launcher_status->ok()) << "the launcher exited 0 after a component was killed";
  report_measurement("launcher_exit", launcher_status->describe());
  // Its own lines (not the components' echoed logs, which name themselves anyway).
  std::string launcher_lines;
  std::istringstream lines(output);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("[launch]", 0) == 0) launcher_lines += line + "\n";
  }
  EXPECT_NE(launcher_lines.find("gpc_controller"), std::string::npos)
      << "the launcher's own lines do not name gpc_controller:\n"
      << launcher_lines;
  const YAML::Node run_json = load_json(dir.file("run/run.json"));
  EXPECT_EQ(run_json["failure"]["process"].as<std::string>(""), "gpc_controller")
      << "run.json failure.process";
  EXPECT_TRUE(sweeper.leftovers().empty())
      << "left behind: " << ::testing::PrintToString(sweeper.leftovers());
  // The killed process could not remove its data-sharing files; the launcher must have.
  std::vector<std::string> new_files;
  for (const std::string& f : data_sharing_files()) {
    if (shm_before.count(f) == 0) new_files.push_back(f);
  }
  EXPECT_TRUE(new_files.empty()) << "stale shared memory after the run: "
                                 << ::testing::PrintToString(new_files);

  // The plant's own account (its --out stats file).
  const YAML::Node plant = load_json(dir.file("run/plant_simulator.json"));
  ASSERT_TRUE(plant) << "no run/plant_simulator.json";
  EXPECT_EQ(number_at(plant, "watchdog_tripped").value_or(-1.0), 1.0);
  const auto after_s = number_at(plant, "watchdog_after_s");
  const auto trip_sample = number_at(plant, "watchdog_sample");
  const auto last_sample = number_at(plant, "last_command_sample");
  ASSERT_TRUE(after_s && trip_sample && last_sample) << "plant_simulator.json lacks watchdog stats";
  report_measurement("plant_watchdog_after", *after_s * 1e3, "ms");
  report_measurement("plant_samples_from_last_command_to_zero_torque", *trip_sample - *last_sample,
                     "");
  EXPECT_LE(*after_s, limit_s);
  // Samples are the plant's own clock: the last command answered sample j (applied over
  // [j, j+1]); zero torque starts at the trip sample, at most timeout/Ts + 1 samples later.
  EXPECT_LE(*trip_sample - *last_sample, command_timeout / Ts + 1.0 + 1e-9);
  report_measurement("last_command_sample_applied", *last_sample, "");
  report_measurement("last_command_sample_sent", static_cast<double>(last_command_sample), "");
  if (const auto exit_code = number_at(plant, "exit_code")) {
    report_measurement("plant_exit_code", *exit_code, "");
  }
}

}  // namespace
}  // namespace pgpc::it
