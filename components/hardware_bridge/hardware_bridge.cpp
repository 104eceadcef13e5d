// hardware_bridge: the robot's drives (or the drive_emulator standing in for them) as a DDS
// process. Same topics as plant_simulator; it owns the sample clock: SampleClockLoop
// (components/loop) over ProtocolDrives (the drive protocol, components/drive_protocol/README.md,
// one target frame per sample).
//
// Ports:
//   out  pgpc/drive_state    DriveState       sample k at t_k: q1 [rad], dq1 [rad/s] (m each, the
//                                             encoders at the joint, from the last actual frame),
//                                             true_pose EMPTY (no one knows it on hardware), valid
//                                             = the frame is fresh and every drive is enabled
//   in   pgpc/drive_command  DriveCommand     torques [N m] (m) for [k, k+1]; applied to k only
//   in   pgpc/status         ComponentStatus  start condition: every node::kClockClients READY
//   out  pgpc/status         ComponentStatus  RUNNING, STOPPED after sample K-1, or FAULT
//
// Realtime only (a lockstep deploy file is a bad config, exit 3): the drives run in wall time.
// Start-up (before any DDS traffic): the handshake (loop/protocol_drives.hpp): a mismatch with
// the robot description exits 3 naming what differs, a drive in fault at start exits 1. After
// every client is READY: enable every drive (timeout: exit 1), then the cyclic exchange:
//   t_k: publish DriveState k (from the actual frame answering target k-1);
//   until min(t_k + 0.8 Ts, last command + command_timeout): wait for DriveCommand k (late:
//   hold the last one, deadline miss; stale/invalid: dropped, counted); clamp to the torque
//   limits (counted); send target k; until t_k+1: receive the actual frame answering k.
// Safe state: the first command without usable control (allocation_status kAllocationSkipped)
// -> quick stop on every drive to the end of the run, FAULT naming the sample, exit 1.
// Watchdogs: no valid command for command_timeout (the plant's rule, inclusive: the wait ends
// at it) -> quick stop on every drive, FAULT, the link keeps running, exit 1 at the end. The
// link's watchdog and a drive's fault: loop/protocol_drives.hpp (FAULT, exit 1).
// Any stop (end of run, fault, SIGINT/SIGTERM, an exception): shutdown, then disable voltage,
// first thing (before waiting for any DDS acknowledgement). Drives that do not confirm it (no
// answer, a drive left enabled) make the exit code 1 whatever the run did.
// Stats (--out DIR/hardware_bridge.json): the loop's figures (loop/node_ports.hpp) and the
// link's (frames sent/received/dropped by reason, the link watchdog, the drives' final states).
//
//   hardware_bridge --deploy FILE [--config FILE] [--domain N] [--out DIR]

#include <cstdint>
#include <string>

#include "config/config_node.hpp"
#include "dds/node.hpp"
#include "loop/bridge_config.hpp"
#include "loop/node_ports.hpp"
#include "loop/protocol_drives.hpp"
#include "loop/sample_clock_loop.hpp"
#include "run/run_setup.hpp"

namespace pgpc {
namespace {

namespace dp = drive_protocol;
constexpr const char* kName = "hardware_bridge";
/// The command for sample k is awaited until t_k + this x Ts at the latest, so that the
/// drives' answer is back before t_k+1 (on loopback the round trip takes tens of microseconds).
constexpr double kCommandWindow = 0.8;

/// Until the loop's ports exist, a start-up fault is thrown (run() maps it to exit 1).
class StartupFaults final : public loop::FaultSink {
 public:
  void fault(const char* reason) override { throw node::Fault(reason); }
};

/// Forwards to the ports once they exist.
class ForwardFaults final : public loop::FaultSink {
 public:
  loop::FaultSink* to = nullptr;
  void fault(const char* reason) override { to->fault(reason); }
};

void log_drives(const loop::ProtocolDrives& drives, const char* when) {
  for (int i = 0; i < drives.client().drive_count(); ++i) {
    const dp::DriveActual& d = drives.client().drive(i);
    dds::log_info("drive %d: %s, code 0x%04X at %s", i, dp::to_string(d.state),
                  static_cast<unsigned>(d.fault_code), when);
  }
}

std::string drive_states(const loop::ProtocolDrives& drives) {
  std::string text;
  for (int i = 0; i < drives.client().drive_count(); ++i) {
    text += std::string(i ? ", " : "") + dp::to_string(drives.client().drive(i).state);
  }
  return text;
}

int run_bridge(node::Node& node) {
  const RunSetup setup = make_run_setup(node.deploy());
  if (node.lockstep()) {
    throw ConfigError(setup.deploy.source +
                      ": timing: lockstep: the hardware bridge runs the real drives in real "
                      "time only (set timing: realtime)");
  }
  const loop::BridgeConfig config = loop::load_bridge_config(node.config_file(setup.deploy.plant));
  const RobotDescription& robot = setup.model->description();
  const int m = setup.model->arm_count();
  dp::ExpectedDrives expected;
  expected.drive_count = m;
  for (int i = 0; i < m; ++i) {
    const auto u = static_cast<std::size_t>(i);
    expected.gear_ratio[u] = robot.arms[u].gear_ratio;
    expected.torque_limit[u] = robot.arms[u].torque_limit;
  }
  expected.sample_time = setup.deploy.Ts;
  expected.tolerance = config.ratio_tolerance;

  loop::LoopConfig loop_config;
  loop_config.samples = static_cast<std::uint64_t>(setup.trajectory->sample_count());
  loop_config.period_ns = node.sample_period().count();
  loop_config.command_timeout_ns = node.command_timeout().count();
  loop_config.command_window = kCommandWindow;
  loop_config.start_delay_ns = 0;  // sample 0 at once: the drives' watchdog runs from enabling
  loop::SampleClockLoop loop;
  loop.configure(loop_config, m, 0);

  loop::MonotonicClock clock(&dds::stop_requested);
  ForwardFaults faults;
  StartupFaults startup;
  faults.to = &startup;
  loop::ProtocolDrives drives;
  try {
    drives.open(config, expected, clock, faults);
    drives.handshake(" (robot description " + setup.deploy.robot + ")");
  } catch (const loop::LinkError& e) {
    throw node::Fault(e.what());
  }
  const dp::IdentityReply& id = drives.client().identity();
  dds::log_info("drives at %s: %s v%u.%u.%u, %d drives, Ts %g s, watchdog %g s",
                config.drives.c_str(), id.robot_name.data(), id.version_major, id.version_minor,
                id.version_patch, id.drive_count, id.sample_time, id.watchdog_timeout);

  node.start_dds();
  dds::Writer<DriveState> states(
      node.participant(), dds::TopicTraits<DriveState>::profile(node.deploy().timing).writer);
  dds::Reader<DriveCommand> commands(
      node.participant(), dds::TopicTraits<DriveCommand>::profile(node.deploy().timing).reader);
  node.wait_for_peers(states, 3);
  node.wait_for_peers(commands, 1);
  node.ready();
  node.wait_until_ready({node::kClockClients.begin(), node::kClockClients.end()});
  loop::NodePorts ports(node, states, commands, m);
  faults.to = &ports;
  const auto finish = [&] {
    drives.disable();  // first: nothing is waited for before the drives are off
    log_drives(drives, "stop");
    loop::report(node, loop, ports, "bridge_step", "bridge_overruns");
    drives.report([&node](const std::string& key, double value) { node.stat(key, value); });
  };
  loop::LoopOutcome outcome = loop::LoopOutcome::kStopped;
  try {
    drives.enable();
    node.running();
    dds::log_info("realtime: %llu samples, Ts = %g s, drives at %s",
                  static_cast<unsigned long long>(loop_config.samples), setup.deploy.Ts,
                  config.drives.c_str());
    outcome = loop.run(clock, drives, ports);
    drives.disable();
  } catch (const loop::LinkError& e) {
    finish();
    throw node::Fault(e.what());
  } catch (...) {
    finish();
    throw;
  }
  node.flush(states);
  finish();
  const loop::LoopStats& s = loop.stats();
  if (!drives.disabled_cleanly()) {
    dds::log_error("shutdown not clean: the drives did not confirm disable voltage (states: %s)",
                   drive_states(drives).c_str());
    return node::kExitFault;
  }
  if (drives.failed() || s.watchdog_tripped || s.safe_state) {
    // Last log line (the launcher quotes it): why the run failed.
    dds::log_error("run failed: %s", ports.first_fault().c_str());
    return node::kExitFault;  // FAULT stays on pgpc/status
  }
  if (outcome == loop::LoopOutcome::kCompleted) node.stopped();
  return node::kExitOk;
}

}  // namespace
}  // namespace pgpc

int main(int argc, char** argv) {
  return pgpc::node::run({pgpc::kName,
                          "The robot's drives over the drive protocol (UDP), owner of the sample "
                          "clock: DriveCommand k in, DriveState k out."},
                         argc, argv, pgpc::run_bridge);
}
