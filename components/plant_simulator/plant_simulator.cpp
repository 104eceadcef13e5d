// plant_simulator: the simulated robot (core/sim/plant_simulator.hpp) as a DDS process. It owns
// the sample clock: SampleClockLoop (components/loop) over SimulatedDrives.
//
// Ports:
//   out  pgpc/drive_state    DriveState       sample k at t_k: q1 [rad], dq1 [rad/s] (m each,
//                                             PlantSimulator::measure: the encoders), true_pose
//                                             [m, m, rad] (evaluation only), valid, stamp_ns
//   in   pgpc/drive_command  DriveCommand     torques [N m] (m) for [k, k+1]; applied to k only
//   in   pgpc/status         ComponentStatus  start condition: every node::kClockClients READY
//   out  pgpc/status         ComponentStatus  RUNNING, STOPPED after sample K-1, or FAULT
//
// lockstep: waits for DriveCommand k (up to node::kLockstepTimeout, then FAULT, exit 1), then
//   integrates [k, k+1]. Deterministic: reproduces gpc_offline's log bit for bit.
// realtime: period Ts on CLOCK_MONOTONIC, sample 0 at start + 2 Ts; command k is awaited until
//   t_k + Ts or the watchdog, whichever is first (loop/sample_clock_loop.hpp); a late one means
//   a deadline miss and the last command is held; a stale one is dropped, counted, never applied.
//   Watchdog: no valid command for command_timeout (inclusive) -> zero torque, FAULT naming the
//   reason; the plant keeps integrating (zero torque) and publishing to the end, then exits 1.
// Safe state (both modes): the first command without usable control (allocation_status
//   kAllocationSkipped) starts zero torque for the rest of the run, FAULT naming the sample;
//   exit 1 at the end. gpc_offline applies the same rule.
// Stats (--out DIR/plant_simulator.json): loop latency "state k published" -> "command k
// received" p50/p99/max [us], deadline misses, stale commands, the watchdog trip.
//
//   plant_simulator --deploy FILE [--config FILE] [--domain N] [--out DIR]

#include <cstdint>
#include <optional>
#include <string>

#include "dds/node.hpp"
#include "loop/node_ports.hpp"
#include "loop/sample_clock_loop.hpp"
#include "loop/simulated_drives.hpp"
#include "run/run_setup.hpp"
#include "sim/plant_config.hpp"

namespace pgpc {
namespace {

constexpr const char* kName = "plant_simulator";

/// Lockstep with each command handled in Fast DDS's receive thread (node::SampleRelay): the
/// command is taken, the plant steps and state k + 1 goes out where the command arrived, without
/// waking this thread. The same steps as SampleClockLoop::run's lockstep, without its waits.
loop::LoopOutcome run_lockstep_in_callback(loop::SampleClockLoop& loop, loop::Clock& clock,
                                           loop::DriveBackend& drives, loop::NodePorts& ports,
                                           dds::Reader<DriveCommand>& commands) {
  ports.set_try_once(true);
  std::optional<loop::LoopOutcome> outcome = loop.begin_lockstep(clock, drives, ports);
  ports.publish_unsent();
  if (outcome) return *outcome;
  {
    node::SampleRelay relay([&] {
      for (;;) {
        const std::uint64_t k = loop.stats().last_sample;
        outcome = loop.advance_lockstep(clock, drives, ports);
        if (outcome) {
          relay.finish();
          return true;
        }
        if (ports.unsent()) return false;                // state k + 1 to serve()
        if (loop.stats().last_sample == k) return true;  // command k not here yet
      }
    });
    relay.attach(commands);
    relay.serve([&] { ports.publish_unsent(); },
                [&] {
                  if (clock.now_ns() >= loop.lockstep_deadline_ns()) {
                    outcome = loop::LoopOutcome::kLockstepTimeout;
                    relay.finish();
                  }
                });
  }  // detached: no callback runs from here on
  loop.end_lockstep(clock);
  if (!outcome) outcome = loop::LoopOutcome::kStopped;
  return *outcome;
}

int run_plant(node::Node& node) {
  RunSetup setup = make_run_setup(node.deploy());
  if (!node.command_line().config_file.empty()) {
    setup.plant = load_plant_config(node.command_line().config_file);
  }
  const Trajectory& trajectory = *setup.trajectory;
  loop::SimulatedDrives drives;
  drives.configure(*setup.plant_model, setup.plant, setup.deploy.Ts, trajectory.pose(0));
  const int m = setup.model->arm_count();
  loop::LoopConfig config;
  config.lockstep = node.lockstep();
  config.samples = static_cast<std::uint64_t>(trajectory.sample_count());
  config.period_ns = node.sample_period().count();
  config.command_timeout_ns = node.command_timeout().count();
  config.start_delay_ns = 2 * config.period_ns;
  config.lockstep_timeout_ns = std::chrono::nanoseconds(node::kLockstepTimeout).count();
  config.poll_ns = std::chrono::nanoseconds(node::kPoll).count();
  loop::SampleClockLoop loop;
  loop.configure(config, m, static_cast<int>(drives.plant().true_pose().size()));

  node.start_dds();
  dds::Writer<DriveState> states(
      node.participant(), dds::TopicTraits<DriveState>::profile(node.deploy().timing).writer);
  dds::Reader<DriveCommand> commands(
      node.participant(), dds::TopicTraits<DriveCommand>::profile(node.deploy().timing).reader);
  node.wait_for_peers(states, 3);    // the planner, the controller and the recorder
  node.wait_for_peers(commands, 1);  // the allocator
  node.ready();
  node.wait_until_ready({node::kClockClients.begin(), node::kClockClients.end()});
  node.running();
  dds::log_info("%s: %llu samples, Ts = %g s", to_string(setup.deploy.timing),
                static_cast<unsigned long long>(config.samples), setup.deploy.Ts);
  loop::MonotonicClock clock(&dds::stop_requested);
  loop::NodePorts ports(node, states, commands, m);
  const loop::LoopOutcome outcome =
      config.lockstep ? run_lockstep_in_callback(loop, clock, drives, ports, commands)
                      : loop.run(clock, drives, ports);
  node.flush(states);
  loop::report(node, loop, ports, "plant_step", "simulator_overruns");
  if (outcome == loop::LoopOutcome::kLockstepTimeout) {
    throw node::Fault("lockstep: no valid DriveCommand for sample " +
                      std::to_string(loop.stats().last_sample) + " within " +
                      std::to_string(node::kLockstepTimeout.count()) + " s");
  }
  const loop::LoopStats& s = loop.stats();
  if (s.watchdog_tripped || s.safe_state) return node::kExitFault;  // FAULT stays on pgpc/status
  if (outcome == loop::LoopOutcome::kCompleted) node.stopped();
  return node::kExitOk;
}

}  // namespace
}  // namespace pgpc

int main(int argc, char** argv) {
  return pgpc::node::run({pgpc::kName,
                          "The simulated robot, owner of the sample clock: DriveCommand k in, "
                          "DriveState k out."},
                         argc, argv, pgpc::run_plant);
}
