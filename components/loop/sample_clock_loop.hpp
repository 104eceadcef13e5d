#pragma once
// SampleClockLoop: the one real-time loop of the sample-clock owner (plant_simulator and
// hardware_bridge), over a DriveBackend, on an injected Clock, with its DDS side behind
// LoopPorts. No DDS, no I/O of its own: tests run it with a fake clock and scripted ports.
//
// Ports (what LoopPorts carries in the processes):
//   out  DriveState k at t_k     (DriveReading of the backend; stamp [ns] on the loop's clock)
//   in   DriveCommand k          (m torques [N m] for [t_k, t_k+1]; checked by the port)
//   out  FAULT reasons, deadline misses
//
// lockstep: publish state k, wait for command k (up to lockstep_timeout, then kLockstepTimeout),
//   step the backend. Deterministic: the order of calls depends on the commands alone.
// realtime: t_k = t_0 + k Ts on the clock; sleep until t_k. A wake more than Ts late (the host
//   stalled the owner) re-anchors the schedule (t_0 moves by the lateness), gives the
//   controller a fresh command window and is counted (overruns). State k goes out; command k
//   is awaited until command_wait_end() (the end of the command window or the watchdog,
//   whichever is first); none: a deadline miss, the last command is held; then
//   watchdog_expired() is asked once, and the backend steps.
// Safe state (both modes): the first command without usable control (skipped) starts the safe
//   state for the rest of the run (zero torque / quick stop), FAULT naming the sample.
// Watchdog (realtime): no valid command for command_timeout -> the safe state, FAULT, to the end.
//
// configure() allocates (every statistic reserved for K samples); run() allocates nothing
// itself (tests/unit/sample_clock_loop_test.cpp counts it).

#include <cstdint>
#include <optional>
#include <vector>

#include "clock.hpp"
#include "drive_backend.hpp"

namespace pgpc::loop {

/// The watchdog rule (one place): tripped when no valid command came for `timeout` up to
/// `now`, inclusive. The loop asks it at the end of each command wait.
constexpr bool watchdog_expired(std::int64_t now_ns, std::int64_t last_command_ns,
                                std::int64_t timeout_ns) noexcept {
  return now_ns - last_command_ns >= timeout_ns;
}

/// The end of the wait for command k: min(t_k + window, last command + timeout), the second
/// only while the watchdog has not tripped. So the safe state starts when command_timeout runs
/// out, not at the next sample boundary.
constexpr std::int64_t command_wait_end(std::int64_t t_k_ns, std::int64_t window_ns,
                                        std::int64_t last_command_ns, std::int64_t timeout_ns,
                                        bool tripped) noexcept {
  const std::int64_t window_end = t_k_ns + window_ns;
  if (tripped) return window_end;
  const std::int64_t watchdog_end = last_command_ns + timeout_ns;
  return watchdog_end < window_end ? watchdog_end : window_end;
}

/// The process's side of the loop (DDS in plant_simulator and hardware_bridge).
class LoopPorts : public FaultSink {
 public:
  enum class Wait : std::uint8_t { kReady, kTimeout, kStopped };
  /// DriveState k.
  virtual void publish_state(std::uint64_t k, const DriveReading& reading,
                             std::int64_t stamp_ns) = 0;
  /// Waits at most timeout_ns for a command to arrive.
  virtual Wait wait_command(std::int64_t timeout_ns) = 0;
  /// Takes the next waiting command that is valid for sample k: m torques into `torque`,
  /// `skipped` = it carries no usable control. Invalid and stale ones are dropped and counted
  /// by the port. False when none is left. The loop takes only the first valid one for k, so
  /// nothing that comes after the genuine command displaces it (take_commands).
  virtual bool take_command(std::uint64_t k, Eigen::Ref<Eigen::VectorXd> torque, bool& skipped) = 0;
  virtual void deadline_miss() noexcept = 0;
};

struct LoopConfig {
  bool lockstep = false;
  std::uint64_t samples = 0;             ///< K
  std::int64_t period_ns = 0;            ///< Ts
  std::int64_t command_timeout_ns = 0;   ///< realtime watchdog
  double command_window = 1.0;           ///< realtime: command k awaited until t_k + this Ts
  std::int64_t start_delay_ns = 0;       ///< realtime: t_0 = now + this
  std::int64_t lockstep_timeout_ns = 0;  ///< lockstep: no command for k within this: give up
  std::int64_t poll_ns = 100000000;      ///< lockstep: wait slices (stop requests are seen)
};

enum class LoopOutcome : std::uint8_t {
  kCompleted,        ///< all K samples ran
  kStopped,          ///< a stop request
  kBackendStopped,   ///< the backend ended the run (a drive fault)
  kLockstepTimeout,  ///< lockstep: no valid command for stats().last_sample in time
};

struct LoopStats {
  std::vector<double> latency_us;    ///< state k stamp -> valid command k taken
  std::vector<double> wake_late_us;  ///< realtime: wake - t_k
  std::vector<double> publish_us;    ///< realtime: measure + publish of state k
  std::vector<double> step_us;       ///< realtime: backend step
  std::uint64_t commands = 0;        ///< valid commands taken (latency_us holds at most K)
  std::uint64_t deadline_misses = 0;
  std::uint64_t overruns = 0;     ///< realtime: periods the owner itself woke more than Ts late
  std::uint64_t last_sample = 0;  ///< the sample being served when run() returned
  double wall_s = 0.0;            ///< first sample to the return of run() [s]
  bool safe_state = false;
  std::uint64_t safe_state_sample = 0;
  bool watchdog_tripped = false;
  double watchdog_after_s = 0.0;
  std::uint64_t watchdog_sample = 0;
  std::int64_t watchdog_ns = 0;  ///< clock time of the trip
  std::uint64_t last_command_sample = 0;
};

class SampleClockLoop {
 public:
  /// Sizes everything for K samples of m drives (pose_size: 3, or 0 where the backend knows no
  /// true pose). Throws std::invalid_argument on a bad config.
  void configure(const LoopConfig& config, int drive_count, int pose_size);
  /// Runs the samples (realtime or lockstep as configured). May be called once per configure.
  LoopOutcome run(Clock& clock, DriveBackend& backend, LoopPorts& ports);
  const LoopStats& stats() const noexcept { return stats_; }
  const LoopConfig& config() const noexcept { return config_; }

  /// Lockstep driven by the arrival of commands instead of run()'s waits (the plant handles a
  /// command in Fast DDS's receive thread, node::SampleRelay): begin_lockstep() measures and
  /// publishes state 0; advance_lockstep(), whenever commands came, takes them and, with the one
  /// for k, steps and publishes state k + 1. Both return the outcome once the run is over
  /// (kCompleted, kBackendStopped), else nothing; end_lockstep() then sets stats().wall_s.
  /// run() in lockstep is the same steps between waits. Once per configure.
  std::optional<LoopOutcome> begin_lockstep(Clock& clock, DriveBackend& backend, LoopPorts& ports);
  std::optional<LoopOutcome> advance_lockstep(Clock& clock, DriveBackend& backend,
                                              LoopPorts& ports);
  void end_lockstep(Clock& clock) noexcept;
  /// Lockstep: when the wait for the current command runs out (kLockstepTimeout) [clock ns].
  std::int64_t lockstep_deadline_ns() const noexcept {
    return stamp_ns_ + config_.lockstep_timeout_ns;
  }

 private:
  LoopOutcome run_lockstep(Clock& clock, DriveBackend& backend, LoopPorts& ports);
  LoopOutcome run_realtime(Clock& clock, DriveBackend& backend, LoopPorts& ports);
  /// Takes waiting commands up to the first valid for k (into torque_; true then). A later
  /// command for k cannot displace it: it stays queued and is dropped as stale at k + 1.
  bool take_commands(std::uint64_t k, std::int64_t stamp_ns, Clock& clock, DriveBackend& backend,
                     LoopPorts& ports);
  void trip_watchdog(std::uint64_t k, std::int64_t now_ns, std::int64_t silent_ns,
                     DriveBackend& backend, LoopPorts& ports);
  static void record(std::vector<double>& v, double value) noexcept;
  /// Lockstep: measures and publishes state k (stamp_ns_).
  void publish_lockstep(std::uint64_t k, Clock& clock, DriveBackend& backend, LoopPorts& ports);

  LoopConfig config_;
  int m_ = 0;
  DriveReading reading_;
  Eigen::VectorXd torque_;
  std::int64_t last_command_ns_ = 0;
  std::int64_t start_ns_ = 0;  ///< lockstep: when begin_lockstep() ran
  std::int64_t stamp_ns_ = 0;  ///< lockstep: the stamp of the state last published
  LoopStats stats_;
};

}  // namespace pgpc::loop
