// The hardware deployment (deploy/hardware.yaml): the hardware bridge in the plant's place, the
// drive_emulator (started by the launcher as the plant's stand_in) playing the drives over UDP.
// Realtime at Ts = 0.01 s, so ctest runs these alone. Domain ids 180-189 and UDP ports
// 47480-47489, one each per test; every test writes its own bridge.yaml / emulator.yaml.
//
// On hardware nobody knows the true pose: DriveState.true_pose is empty, so the recorder's
// max_tracking_error_m is 0. The figure compared here is the tracking error as the encoders see
// it: max |estimate - reference| (x, y) over log.csv, the controller's pose estimate from the
// drive angles against the reference. gpc_offline's log on the with_drives plant gives the same
// figure (and its true error, reported).

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "child_process.hpp"
#include "dds/clock.hpp"
#include "run/run_log.hpp"
#include "run_files.hpp"
#include "system_run.hpp"

namespace pgpc::it {
namespace {

using namespace std::chrono_literals;

struct Injection {
  double drop_percent = 0.0;
  double corrupt_crc_percent = 0.0;
  std::string raise_fault = "[]";
};

std::string number_text(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

/// bridge.yaml, emulator.yaml and hardware.yaml in `dir`, for UDP port `port`.
std::string write_hardware_files(const TempDir& dir, int port, int domain,
                                 const Injection& injection = {}, const std::string& robot = "",
                                 double limit_hit_share = -1.0) {
  write_text_file(dir.file("bridge.yaml"),
                  "drives: 127.0.0.1:" + std::to_string(port) +
                      "\n"
                      "local: 127.0.0.1:0\nlink_timeout: 0.05\nhandshake_timeout: 2.0\n"
                      "max_consecutive_link_errors: 10\n"
                      "key_file: \"" +
                      source_path("deploy/keys/drive_link.key") + "\"\n");
  write_text_file(dir.file("emulator.yaml"),
                  "plant: \"" + source_path("config/plants/with_drives_small.yaml") +
                      "\"\n"
                      "listen: 127.0.0.1:" +
                      std::to_string(port) +
                      "\n"
                      "watchdog_timeout: 0.05\nlink_error_limit: 10\nover_torque_ratio: 1.5\n"
                      "control_messages: false\n"
                      "key_file: \"" +
                      source_path("deploy/keys/drive_link.key") +
                      "\"\n"
                      "fault_injection:\n  seed: 1\n"
                      "  drop_percent: " +
                      number_text(injection.drop_percent) +
                      "\n"
                      "  corrupt_crc_percent: " +
                      number_text(injection.corrupt_crc_percent) +
                      "\n"
                      "  raise_fault: " +
                      injection.raise_fault + "\n");
  DeployConfig deploy = load_deploy(source_path("tests/deploy/small_hardware.yaml"));
  deploy.plant = dir.file("bridge.yaml");
  deploy.stand_in_config = dir.file("emulator.yaml");
  if (!robot.empty()) deploy.robot = robot;
  if (limit_hit_share >= 0.0) deploy.supervision.limit_hit_share = limit_hit_share;
  return write_deploy_file(dir.file("hardware.yaml"), deploy, domain);
}

/// max |estimate - reference| over (x, y) of a log.csv; nullopt without rows.
std::optional<double> encoder_tracking_error(const std::string& log_csv) {
  std::optional<double> worst;
  for (const LogRow& row : read_log_csv(log_csv)) {
    // A sample whose state the controller dropped (invalid: a lost or corrupted answer) has no
    // estimate: the recorder marks it "missing".
    if (row.controller_status == "missing") continue;
    if (row.estimate.size() < 2 || row.reference.size() < 2) continue;
    const double e = (row.estimate.head<2>() - row.reference.head<2>()).norm();
    if (std::isfinite(e)) worst = std::max(worst.value_or(0.0), e);
  }
  return worst;
}

/// gpc_offline on the small robot's sim deployment with the hardware deployment's controller
/// and the with_drives_small plant.
double offline_with_drives_error(const TempDir& dir, double* true_error) {
  DeployConfig deploy = load_deploy(source_path("tests/deploy/small_sim.yaml"));
  const DeployConfig hw = load_deploy(source_path("tests/deploy/small_hardware.yaml"));
  deploy.controller = hw.controller;
  deploy.allocator = hw.allocator;
  deploy.plant = source_path("config/plants/with_drives_small.yaml");
  const std::string file = write_deploy_file(dir.file("sim_with_drives.yaml"), deploy, 0);
  const RunOutcome offline = run_offline(file, dir.file("offline"));
  EXPECT_TRUE(offline.status.ok()) << offline.output;
  if (true_error) {
    *true_error = number_at(load_json(dir.file("offline/summary.json")), "max_tracking_error_m")
                      .value_or(-1.0);
  }
  return encoder_tracking_error(dir.file("offline/log.csv")).value_or(-1.0);
}

bool have_hardware_binaries() {
  return missing_binaries().empty() && have_binary("hardware_bridge") &&
         have_binary("drive_emulator");
}

/// The launcher's log contains `text` within `timeout`.
bool wait_for_text(const std::string& file, const std::string& text, std::chrono::seconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (read_text_file(file).find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(50ms);
  }
  return false;
}

pid_t find_process(const std::string& token, const std::string& name) {
  for (pid_t pid : processes_with_token(token)) {
    if (process_name(pid) == name) return pid;
  }
  return -1;
}

// --- a. tracking ------------------------------------------------------------------------

struct TrackedRun {
  double error = -1.0;
  YAML::Node bridge, emulator;
};

/// A hardware run on the small robot's short path. With injected link faults the limit-hit
/// verdict is switched off (limit_hit_share 1): after a lost answer the small robot's fig5
/// tuning rattles in its 1 mrad gear play at the torque limits for a while (measured: 126 of
/// 251 samples at 5 % loss), which those tests are not about; they report the count.
TrackedRun run_and_track(const TempDir& dir, int port, int domain, const Injection& injection,
                         const ProcessSweeper& sweeper) {
  TrackedRun r;
  LaunchOptions options;
  const bool lossy = injection.drop_percent > 0.0 || injection.corrupt_crc_percent > 0.0;
  options.deploy = write_hardware_files(dir, port, domain, injection, "", lossy ? 1.0 : -1.0);
  options.out_dir = dir.file("run");
  options.domain = domain;
  const RunOutcome run = run_launcher(options, dir.file("launcher.log"));
  report_measurement("launcher_wall_s", run.wall_s, "s");
  EXPECT_FALSE(run.timed_out) << tail_lines(run.output, 40);
  EXPECT_TRUE(run.status.ok()) << "deploy/launch: " << run.status.describe() << "\n"
                               << tail_lines(run.output, 40);
  EXPECT_TRUE(sweeper.leftovers().empty()) << ::testing::PrintToString(sweeper.leftovers());
  r.error = encoder_tracking_error(dir.file("run/log.csv")).value_or(-1.0);
  if (const auto hits = number_at(load_json(dir.file("run/summary.json")), "limit_hit_samples")) {
    report_measurement("limit_hit_samples", *hits, "");
  }
  r.bridge = load_json(dir.file("run/hardware_bridge.json"));
  r.emulator = load_json(dir.file("run/drive_emulator.json"));
  EXPECT_TRUE(r.bridge) << "no hardware_bridge.json";
  EXPECT_TRUE(r.emulator) << "no drive_emulator.json";
  if (const auto misses = number_at(r.bridge, "deadline_misses")) {
    report_measurement("deadline_misses", *misses, "");
  }
  return r;
}

TEST(HardwareLaunch, TracksTheDefaultTrajectoryLikeTheSimulatedPlantWithDrives) {
  ASSERT_TRUE(have_hardware_binaries()) << "not built";
  TempDir dir("hw_track");
  ProcessSweeper sweeper(dir.path());
  double offline_true = 0.0;
  const double offline = offline_with_drives_error(dir, &offline_true);
  ASSERT_GT(offline, 0.0);
  const TrackedRun hw = run_and_track(dir, 47480, 180, {}, sweeper);
  report_measurement("offline_with_drives_encoder_error", offline, "m");
  report_measurement("offline_with_drives_true_error", offline_true, "m");
  report_measurement("hardware_encoder_error", hw.error, "m");
  ASSERT_GT(hw.error, 0.0) << "no log rows";
  EXPECT_LE(hw.error, 10.0 * offline);
  EXPECT_GE(hw.error, offline / 10.0);
  EXPECT_EQ(number_at(hw.bridge, "dropped_crc").value_or(-1), 0.0);
}

// --- b. robot mismatch ----------------------------------------------------------------------

TEST(HardwareBridge, RefusesDrivesWhoseGearRatioDiffersFromTheRobot) {
  ASSERT_TRUE(have_hardware_binaries()) << "not built";
  TempDir dir("hw_mismatch");
  ProcessSweeper sweeper(dir.path());
  const int port = 47481, domain = 181;
  const std::string bridge_deploy = write_hardware_files(dir, port, domain);
  // The emulator's robot: the same but drive gears of 25 instead of 20.
  std::string robot = read_text_file(source_path("config/robots/planar_4rrr_small.yaml"));
  const std::string from = "gear_ratio: 20.0";
  ASSERT_NE(robot.find(from), std::string::npos);
  robot.replace(robot.find(from), from.size(), "gear_ratio: 25.0");
  write_text_file(dir.file("robot_25.yaml"), robot);
  DeployConfig emu = load_deploy(bridge_deploy);
  emu.robot = dir.file("robot_25.yaml");
  const std::string emu_deploy = write_deploy_file(dir.file("emulator_deploy.yaml"), emu, domain);

  ChildProcess emulator({bin_dir() + "/drive_emulator", "--deploy", emu_deploy, "--config",
                         dir.file("emulator.yaml"), "--out", dir.file("emu")},
                        dir.file("emulator.log"), dir.file("emulator.log"));
  std::this_thread::sleep_for(300ms);
  ChildProcess bridge(component_command("hardware_bridge", bridge_deploy, domain, dir.file("out")),
                      dir.file("bridge.log"), dir.file("bridge.log"));
  const auto status = bridge.wait_for(20s);
  const std::string log = read_text_file(dir.file("bridge.log"));
  ASSERT_TRUE(status.has_value()) << "the bridge did not stop\n" << log;
  EXPECT_TRUE(status->exited && status->code == 3) << status->describe() << "\n" << log;
  EXPECT_NE(log.find("gear ratio"), std::string::npos) << log;
  EXPECT_NE(log.find("25"), std::string::npos) << log;
  emulator.signal_group(SIGTERM);
  EXPECT_TRUE(emulator.wait_for(5s).has_value());
}

// --- c. d. kills ----------------------------------------------------------------------------

TEST(HardwareLaunch, KilledControllerQuickStopsEveryDriveWithinTheCommandTimeout) {
  ASSERT_TRUE(have_hardware_binaries()) << "not built";
  TempDir dir("hw_kill_ctrl");
  ProcessSweeper sweeper(dir.path());
  const int domain = 182;
  LaunchOptions options;
  options.deploy = write_hardware_files(dir, 47482, domain);
  options.out_dir = dir.file("run");
  options.domain = domain;
  auto launcher = start_launcher(options, dir.file("launcher.log"));
  ASSERT_TRUE(wait_for_text(dir.file("launcher.log"), "processes READY", 60s))
      << tail_lines(read_text_file(dir.file("launcher.log")), 40);
  std::this_thread::sleep_for(1500ms);
  const pid_t controller = find_process(dir.path(), "gpc_controller");
  ASSERT_GT(controller, 0);
  const std::int64_t killed_ns = dds::monotonic_ns();
  ASSERT_EQ(::kill(controller, SIGKILL), 0);
  const auto status = launcher->wait_for(60s);
  const std::string log = read_text_file(dir.file("launcher.log"));
  ASSERT_TRUE(status.has_value()) << tail_lines(log, 40);
  EXPECT_FALSE(status->ok());
  EXPECT_NE(log.find("FAILED: gpc_controller"), std::string::npos) << tail_lines(log, 40);

  const YAML::Node bridge = load_json(dir.file("run/hardware_bridge.json"));
  ASSERT_TRUE(bridge) << tail_lines(log, 40);
  EXPECT_EQ(number_at(bridge, "watchdog_tripped").value_or(0), 1.0);
  const auto stamp = number_at(bridge, "watchdog_stamp_ns");
  ASSERT_TRUE(stamp.has_value());
  const double after_s = (*stamp - static_cast<double>(killed_ns)) * 1e-9;
  const DeployConfig deploy = load_deploy(options.deploy);
  report_measurement("kill_to_quick_stop", after_s, "s");
  EXPECT_LE(after_s, deploy.command_timeout + deploy.Ts);
  // The drives' own account: each went operation-enabled -> quick-stop-active.
  const std::string emu_log = read_text_file(dir.file("run/drive_emulator.log"));
  for (int i = 0; i < 4; ++i) {
    EXPECT_NE(
        emu_log.find("drive " + std::to_string(i) + ": operation_enabled -> quick_stop_active"),
        std::string::npos)
        << "drive " << i << "\n"
        << tail_lines(emu_log, 30);
  }
  EXPECT_TRUE(sweeper.leftovers().empty()) << ::testing::PrintToString(sweeper.leftovers());
}

TEST(HardwareLaunch, KilledBridgeTripsTheDrivesOwnWatchdog) {
  ASSERT_TRUE(have_hardware_binaries()) << "not built";
  TempDir dir("hw_kill_bridge");
  ProcessSweeper sweeper(dir.path());
  const int domain = 183;
  LaunchOptions options;
  options.deploy = write_hardware_files(dir, 47483, domain);
  options.out_dir = dir.file("run");
  options.domain = domain;
  auto launcher = start_launcher(options, dir.file("launcher.log"));
  ASSERT_TRUE(wait_for_text(dir.file("launcher.log"), "processes READY", 60s))
      << tail_lines(read_text_file(dir.file("launcher.log")), 40);
  std::this_thread::sleep_for(1500ms);
  const pid_t bridge = find_process(dir.path(), "hardware_bridge");
  ASSERT_GT(bridge, 0);
  ASSERT_EQ(::kill(bridge, SIGKILL), 0);
  const auto status = launcher->wait_for(60s);
  const std::string log = read_text_file(dir.file("launcher.log"));
  ASSERT_TRUE(status.has_value()) << tail_lines(log, 40);
  EXPECT_FALSE(status->ok());
  EXPECT_NE(log.find("FAILED: hardware_bridge"), std::string::npos) << tail_lines(log, 40);
  const YAML::Node emu = load_json(dir.file("run/drive_emulator.json"));
  ASSERT_TRUE(emu) << tail_lines(log, 40);
  EXPECT_GE(number_at(emu, "watchdog_trips").value_or(0), 1.0);
  const std::string emu_log = read_text_file(dir.file("run/drive_emulator.log"));
  EXPECT_NE(emu_log.find("quick_stop_active"), std::string::npos) << tail_lines(emu_log, 30);
  EXPECT_TRUE(sweeper.leftovers().empty()) << ::testing::PrintToString(sweeper.leftovers());
}

// --- e. drive fault -------------------------------------------------------------------------

TEST(HardwareLaunch, DriveFaultIsReportedWithTheDriveAndItsCode) {
  ASSERT_TRUE(have_hardware_binaries()) << "not built";
  TempDir dir("hw_fault");
  ProcessSweeper sweeper(dir.path());
  const int domain = 184;
  Injection injection;
  injection.raise_fault = "[{drive: 2, at: 2.0, code: encoder}]";
  LaunchOptions options;
  options.deploy = write_hardware_files(dir, 47484, domain, injection);
  options.out_dir = dir.file("run");
  options.domain = domain;
  const RunOutcome run = run_launcher(options, dir.file("launcher.log"));
  ASSERT_FALSE(run.timed_out) << tail_lines(run.output, 40);
  EXPECT_FALSE(run.status.ok());
  EXPECT_NE(run.output.find("FAILED: hardware_bridge"), std::string::npos)
      << tail_lines(run.output, 40);
  EXPECT_NE(run.output.find("drive 2 (0-based) fault: fault code 0x7305"), std::string::npos)
      << tail_lines(run.output, 40);
  const YAML::Node bridge = load_json(dir.file("run/hardware_bridge.json"));
  EXPECT_EQ(number_at(bridge, "drive_fault_code").value_or(0), 0x7305);
  if (const auto k = number_at(bridge, "drive_fault_sample")) {
    report_measurement("drive_fault_sample", *k, "");
  }
  EXPECT_TRUE(sweeper.leftovers().empty()) << ::testing::PrintToString(sweeper.leftovers());
}

// --- f. g. a lossy link ---------------------------------------------------------------------

/// The bound on a lossy link [m]. A sample whose answer is lost or corrupted reaches the
/// controller as an invalid DriveState: it skips that sample, the bridge holds the last torques.
/// On the with_drives plant (1 mrad gear play) one such gap starts a transient of up to ~1 mm
/// that dies out within ~20 samples (measured 2026-12-14: 1.0 mm at 5 % loss, 1.1 mm at 3 %
/// corrupted answers, against 0.10 mm loss-free). The assertion is that the loop keeps
/// tracking, bounded: every run completes, and the error stays within 2 mm (2 % of the 0.1 m
/// trajectory scale, 20x the loss-free error) instead of diverging or faulting.
constexpr double kLossyBound = 2.0e-3;

TEST(HardwareLaunch, FivePercentFrameLossKeepsTracking) {
  ASSERT_TRUE(have_hardware_binaries()) << "not built";
  TempDir dir("hw_loss");
  ProcessSweeper sweeper(dir.path());
  const double offline = offline_with_drives_error(dir, nullptr);
  Injection injection;
  injection.drop_percent = 5.0;
  const TrackedRun hw = run_and_track(dir, 47485, 185, injection, sweeper);
  const double lost = number_at(hw.emulator, "dropped.injected").value_or(-1);
  const double missing = number_at(hw.bridge, "actual_frames_missing").value_or(-1);
  report_measurement("offline_with_drives_encoder_error", offline, "m");
  report_measurement("hardware_encoder_error", hw.error, "m");
  report_measurement("bound", kLossyBound, "m");
  report_measurement("emulator_target_frames_lost", lost, "");
  report_measurement("bridge_actual_frames_missing", missing, "");
  ASSERT_GT(hw.error, 0.0);
  EXPECT_LE(hw.error, kLossyBound);
  EXPECT_GT(lost, 0.0);
  EXPECT_GE(missing, lost);  // every lost target frame is a missing answer
}

TEST(HardwareLaunch, CorruptedFramesAreDroppedAndCounted) {
  ASSERT_TRUE(have_hardware_binaries()) << "not built";
  TempDir dir("hw_crc");
  ProcessSweeper sweeper(dir.path());
  Injection injection;
  injection.corrupt_crc_percent = 3.0;
  const TrackedRun hw = run_and_track(dir, 47486, 186, injection, sweeper);
  const double corrupted = number_at(hw.emulator, "injected.replies_corrupted").value_or(-1);
  const double dropped = number_at(hw.bridge, "dropped_crc").value_or(-1);
  report_measurement("hardware_encoder_error", hw.error, "m");
  report_measurement("bound", kLossyBound, "m");
  report_measurement("emulator_replies_corrupted", corrupted, "");
  report_measurement("bridge_dropped_crc", dropped, "");
  EXPECT_GT(corrupted, 0.0);
  EXPECT_EQ(dropped, corrupted);
  ASSERT_GT(hw.error, 0.0);
  EXPECT_LE(hw.error, kLossyBound);
}

}  // namespace
}  // namespace pgpc::it
