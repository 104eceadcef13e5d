#pragma once
// The DDS side of a SampleClockLoop (plant_simulator, hardware_bridge): DriveState out,
// DriveCommand in (checked by node::accept_command, the one rule for every consumer of
// commands), FAULT and the deadline-miss counter on pgpc/status, and the loop's statistics in
// the node's stats file.

#include <string>

#include "dds/node.hpp"
#include "sample_clock_loop.hpp"

namespace pgpc::loop {

class NodePorts final : public LoopPorts {
 public:
  /// m: the drives a valid command carries torques for. The endpoints outlive this.
  NodePorts(node::Node& node, dds::Writer<DriveState>& states, dds::Reader<DriveCommand>& commands,
            int m);

  void publish_state(std::uint64_t k, const DriveReading& reading, std::int64_t stamp_ns) override;
  Wait wait_command(std::int64_t timeout_ns) override;
  bool take_command(std::uint64_t k, Eigen::Ref<Eigen::VectorXd> torque, bool& skipped) override;
  void deadline_miss() noexcept override { node_.status().count_deadline_miss(); }
  /// FAULT on pgpc/status; the first one is kept for the last log line.
  void fault(const char* reason) override;

  /// Lockstep in Fast DDS's receive thread (node::SampleRelay): publish_state() tries write()
  /// once, and a state it refused (a KEEP_ALL history full) waits for publish_unsent(), from
  /// the component's thread (node::Node::publish retries there).
  void set_try_once(bool on) noexcept { try_once_ = on; }
  bool unsent() const noexcept { return unsent_; }
  void publish_unsent();

  std::uint64_t stale() const noexcept { return stale_; }
  std::uint64_t invalid() const noexcept { return invalid_; }
  const std::string& first_fault() const noexcept { return first_fault_; }

 private:
  node::Node& node_;
  dds::Writer<DriveState>& states_;
  dds::Reader<DriveCommand>& commands_;
  int m_;
  DriveState state_ = dds::make_sample<DriveState>();
  DriveCommand command_ = dds::make_sample<DriveCommand>();
  std::uint64_t stale_ = 0, invalid_ = 0;
  bool try_once_ = false;
  bool unsent_ = false;
  std::string first_fault_;
};

/// The loop's figures into the node's stats file (plant_simulator.json, hardware_bridge.json):
/// loop_latency, commands, stale/invalid commands, loop_wall_s, samples_per_s, the watchdog and
/// the safe state; in realtime also wake_late, state_publish, <step_key> and <overrun_key>.
void report(node::Node& node, const SampleClockLoop& loop, const NodePorts& ports,
            const char* step_key, const char* overrun_key);

}  // namespace pgpc::loop
