#include "node_ports.hpp"

#include "dds/node_message.hpp"

namespace pgpc::loop {

NodePorts::NodePorts(node::Node& node, dds::Writer<DriveState>& states,
                     dds::Reader<DriveCommand>& commands, int m)
    : node_(node), states_(states), commands_(commands), m_(m) {}

void NodePorts::publish_state(std::uint64_t k, const DriveReading& reading, std::int64_t stamp_ns) {
  state_.sample(k);
  node::assign(dds::q1(state_), reading.q1);
  node::assign(dds::dq1(state_), reading.dq1);
  node::assign(dds::true_pose(state_), reading.true_pose);
  state_.valid(reading.valid);
  state_.stamp_ns(stamp_ns);
  if (try_once_) {
    if (!states_.write(state_)) {
      unsent_ = true;
      return;
    }
  } else {
    node_.publish(states_, state_);
  }
  node_.status().count_sample(k);
}

void NodePorts::publish_unsent() {
  if (!unsent_) return;
  node_.publish(states_, state_);
  node_.status().count_sample(state_.sample());
  unsent_ = false;
}

LoopPorts::Wait NodePorts::wait_command(std::int64_t timeout_ns) {
  switch (commands_.wait(std::chrono::nanoseconds(timeout_ns))) {
    case dds::WaitResult::kReady:
      return Wait::kReady;
    case dds::WaitResult::kStopped:
      return Wait::kStopped;
    default:
      return Wait::kTimeout;
  }
}

bool NodePorts::take_command(std::uint64_t k, Eigen::Ref<Eigen::VectorXd> torque, bool& skipped) {
  while (commands_.take(command_) == dds::TakeResult::kSample) {
    if (!node::accept_command(node_, command_.sample(), dds::torque(command_), k, m_, stale_,
                              invalid_)) {
      continue;
    }
    torque = node::as_vector(dds::torque(command_));
    skipped = command_.allocation_status() == kAllocationSkipped;
    return true;
  }
  return false;
}

void NodePorts::fault(const char* reason) {
  if (first_fault_.empty()) first_fault_ = reason;
  node_.fault(reason);
}

void report(node::Node& node, const SampleClockLoop& loop, const NodePorts& ports,
            const char* step_key, const char* overrun_key) {
  const LoopStats& s = loop.stats();
  const bool realtime = !loop.config().lockstep;
  node.stat("loop_latency", percentiles(s.latency_us));
  node.stat("commands", static_cast<double>(s.commands));
  if (realtime) {
    node.stat("wake_late", percentiles(s.wake_late_us));
    node.stat("state_publish", percentiles(s.publish_us));
    node.stat(step_key, percentiles(s.step_us));
  }
  node.stat("stale_commands", static_cast<double>(ports.stale()));
  node.stat("invalid_commands", static_cast<double>(ports.invalid()));
  node.stat("loop_wall_s", s.wall_s);
  node.stat("samples_per_s",
            s.wall_s > 0 ? static_cast<double>(loop.config().samples) / s.wall_s : 0.0);
  if (realtime) node.stat(overrun_key, static_cast<double>(s.overruns));
  node.stat("safe_state", s.safe_state ? 1.0 : 0.0);
  if (s.safe_state) node.stat("safe_state_sample", static_cast<double>(s.safe_state_sample));
  node.stat("watchdog_tripped", s.watchdog_tripped ? 1.0 : 0.0);
  if (s.watchdog_tripped) {
    node.stat("watchdog_after_s", s.watchdog_after_s);
    node.stat("watchdog_sample", static_cast<double>(s.watchdog_sample));
    node.stat("watchdog_stamp_ns", static_cast<double>(s.watchdog_ns));
    node.stat("last_command_sample", static_cast<double>(s.last_command_sample));
  }
}

}  // namespace pgpc::loop
