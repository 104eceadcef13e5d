// plant_simulator: the simulated robot (core/sim/plant_simulator.hpp) as a DDS process. It owns
// the sample clock: it numbers the samples and, in realtime mode, keeps the period Ts.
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
// realtime: period Ts on CLOCK_MONOTONIC (clock_nanosleep TIMER_ABSTIME). State k goes out at
//   t_k; command k is awaited until t_k + Ts; a late one means a deadline miss and the last
//   command is held; a command for an older sample is stale: dropped, counted, never applied.
//   Watchdog: no valid command for command_timeout -> zero torque, FAULT naming the reason; the
//   plant keeps integrating (zero torque) and publishing to the end, then exits 1.
// Safe state (both modes): the first command without usable control (allocation_status
//   kAllocationSkipped: the controller's status was not usable, e.g. a following-error fault)
//   starts zero torque for the rest of the run, whatever later commands say; FAULT naming the
//   sample; exit 1 at the end. gpc_offline applies the same rule.
// Stats (--out DIR/plant_simulator.json): loop latency "state k published" -> "command k
// received" p50/p99/max [us], deadline misses, stale commands, the watchdog trip.
//
//   plant_simulator --deploy FILE [--config FILE] [--domain N] [--out DIR]

#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "dds/node.hpp"
#include "dds/node_message.hpp"
#include "loop_setup.hpp"
#include "sim/plant_config.hpp"
#include "sim/plant_simulator.hpp"

namespace pgpc {
namespace {

using dds::TakeResult;
using dds::WaitResult;
using ull = unsigned long long;

constexpr const char* kName = "plant_simulator";

/// Sleeps until the CLOCK_MONOTONIC time t_ns (dds::monotonic_ns's base); false on a stop.
bool sleep_until(std::int64_t t_ns) noexcept {
  timespec t{};
  t.tv_sec = static_cast<time_t>(t_ns / 1000000000);
  t.tv_nsec = static_cast<long>(t_ns % 1000000000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) == EINTR) {
    if (dds::stop_requested()) return false;
  }
  return !dds::stop_requested();
}

/// The plant process: set up from the deploy file, then one of the two timing loops.
class PlantProcess {
 public:
  explicit PlantProcess(node::Node& node)
      : node_(node), setup_(load_loop_setup(node.deploy().source)) {
    if (!node.command_line().config_file.empty()) {
      setup_.plant = load_plant_config(node.command_line().config_file);
    }
    const Trajectory& trajectory = *setup_.trajectory;
    plant_.configure(*setup_.plant_model, setup_.plant, setup_.deploy.Ts, trajectory.pose(0));
    m_ = setup_.model->arm_count();
    K_ = static_cast<std::uint64_t>(trajectory.sample_count());
    q1_.resize(m_);
    dq1_.resize(m_);
    torque_ = Eigen::VectorXd::Zero(m_);
    zero_ = Eigen::VectorXd::Zero(m_);
    latency_us_.reserve(K_);
    wake_late_us_.reserve(K_);
    publish_us_.reserve(K_);
    step_us_.reserve(K_);
  }

  int run() {
    node_.start_dds();
    const bool lockstep = node_.lockstep();
    states_.emplace(node_.participant(), lockstep ? "pgpc_drive_state_lockstep_writer"
                                                  : dds::TopicTraits<DriveState>::kWriterProfile);
    commands_.emplace(node_.participant());
    node_.wait_for_peers(*states_, 3);    // the planner, the controller and the recorder
    node_.wait_for_peers(*commands_, 1);  // the allocator
    node_.ready();
    node_.wait_until_ready({node::kClockClients.begin(), node::kClockClients.end()});
    node_.running();
    dds::log_info("%s: %llu samples, Ts = %g s", to_string(setup_.deploy.timing),
                  static_cast<ull>(K_), setup_.deploy.Ts);
    const std::int64_t loop_start = dds::monotonic_ns();
    const bool completed = lockstep ? run_lockstep() : run_realtime();
    loop_wall_s_ = static_cast<double>(dds::monotonic_ns() - loop_start) * 1e-9;
    node_.flush(*states_);
    report();
    if (watchdog_tripped_ || safe_state_) return node::kExitFault;  // FAULT stays on pgpc/status
    if (completed) node_.stopped();
    return node::kExitOk;
  }

 private:
  /// Measures and publishes DriveState k; returns the time it went out.
  std::int64_t publish_state(std::uint64_t k) {
    plant_.measure(q1_, dq1_);
    state_.sample(k);
    node::assign(state_.q1(), q1_);
    node::assign(state_.dq1(), dq1_);
    node::assign(state_.true_pose(), plant_.true_pose());
    state_.valid(true);
    state_.stamp_ns(dds::monotonic_ns());
    node_.publish(*states_, state_);
    node_.status().count_sample(k);
    return state_.stamp_ns();
  }

  /// Takes every command waiting (the reader keeps them all: profiles.xml); true (and torque_
  /// set) if one is a valid command for k. The first valid one for k is applied; another for k
  /// is dropped and counted, so nothing that comes after the genuine command displaces it.
  bool take_command(std::uint64_t k, std::int64_t published_ns) {
    bool got = false;
    while (commands_->take(command_) == TakeResult::kSample) {
      const std::uint64_t j = command_.sample();
      if (!node::accept_command(node_, j, command_.torque(), k, m_, stale_, invalid_)) continue;
      if (got) {
        node_.drop("DriveCommand %llu: a second one for the sample (the first is applied)",
                   static_cast<unsigned long long>(j));
        continue;
      }
      const std::int64_t now = dds::monotonic_ns();
      latency_us_.push_back(static_cast<double>(now - published_ns) * 1e-3);
      last_command_ns_ = now;
      last_command_sample_ = j;
      torque_ = node::as_vector(command_.torque());
      if (command_.allocation_status() == kAllocationSkipped && !safe_state_) enter_safe_state(j);
      got = true;
    }
    return got;
  }

  bool run_lockstep() {
    for (std::uint64_t k = 0; k < K_; ++k) {
      const std::int64_t published = publish_state(k);
      const std::int64_t deadline =
          published + std::chrono::nanoseconds(node::kLockstepTimeout).count();
      bool got = false;
      while (!got) {
        if (dds::stop_requested()) return false;
        const std::int64_t left = deadline - dds::monotonic_ns();
        if (left <= 0) {
          throw node::Fault("lockstep: no valid DriveCommand for sample " + std::to_string(k) +
                            " within " + std::to_string(node::kLockstepTimeout.count()) + " s");
        }
        if (commands_->wait(std::min(std::chrono::nanoseconds(left),
                                     std::chrono::nanoseconds(node::kPoll))) ==
            WaitResult::kReady) {
          got = take_command(k, published);
        }
      }
      plant_.step(safe_state_ ? zero_ : torque_);
    }
    return true;
  }

  bool run_realtime() {
    const std::int64_t Ts = node_.sample_period().count();
    const std::int64_t timeout = node_.command_timeout().count();
    std::int64_t t0 = dds::monotonic_ns() + 2 * Ts;
    last_command_ns_ = t0;
    for (std::uint64_t k = 0; k < K_; ++k) {
      std::int64_t t_k = t0 + static_cast<std::int64_t>(k) * Ts;
      if (!sleep_until(t_k)) return false;
      const std::int64_t woke = dds::monotonic_ns();
      wake_late_us_.push_back(static_cast<double>(woke - t_k) * 1e-3);
      if (woke - t_k > Ts) {
        // The simulator itself lost real time (it woke more than a period late: the host
        // stalled it). Simulated time stood still meanwhile, so the schedule is re-anchored
        // instead of racing through the missed periods, and the controller gets a fresh
        // command window: its silence during our stall is not its fault. Counted apart.
        ++overruns_;
        t0 += woke - t_k;
        t_k = woke;
        last_command_ns_ = std::max(last_command_ns_, woke);
      }
      const std::int64_t published = publish_state(k);
      publish_us_.push_back(static_cast<double>(dds::monotonic_ns() - woke) * 1e-3);
      bool got = false;
      for (std::int64_t now = dds::monotonic_ns(); !got; now = dds::monotonic_ns()) {
        // Wait for command k until the end of the period, or until the command watchdog
        // expires, whichever is first: the safe state starts when command_timeout runs out,
        // not at the next sample boundary.
        std::int64_t until = t_k + Ts;
        if (!watchdog_tripped_) until = std::min(until, last_command_ns_ + timeout);
        if (now >= until) break;
        const WaitResult waited = commands_->wait(std::chrono::nanoseconds(until - now));
        if (waited == WaitResult::kStopped) return false;
        if (waited == WaitResult::kReady) got = take_command(k, published);
      }
      if (!got) node_.status().count_deadline_miss();  // the last command is held
      const std::int64_t silent = dds::monotonic_ns() - last_command_ns_;
      if (!watchdog_tripped_ && silent >= timeout) trip_watchdog(k, silent);
      const std::int64_t before_step = dds::monotonic_ns();
      plant_.step(watchdog_tripped_ || safe_state_ ? zero_ : torque_);
      step_us_.push_back(static_cast<double>(dds::monotonic_ns() - before_step) * 1e-3);
    }
    return true;
  }

  void enter_safe_state(std::uint64_t k) {
    safe_state_ = true;
    safe_state_sample_ = k;
    char reason[128];
    std::snprintf(reason, sizeof reason,
                  "safe state: no usable control in DriveCommand %llu (allocation skipped): zero "
                  "torque to the end of the run",
                  static_cast<ull>(k));
    node_.fault(reason);
  }

  void trip_watchdog(std::uint64_t k, std::int64_t silent_ns) {
    watchdog_tripped_ = true;
    watchdog_after_s_ = static_cast<double>(silent_ns) * 1e-9;
    watchdog_sample_ = k;
    char reason[128];
    std::snprintf(reason, sizeof reason,
                  "watchdog: no valid drive command for %.3f s (command_timeout %.3f s): zero "
                  "torque from sample %llu",
                  watchdog_after_s_, setup_.deploy.command_timeout, static_cast<ull>(k));
    node_.fault(reason);
  }

  void report() {
    node_.stat("loop_latency", node::percentiles(latency_us_));
    node_.stat("commands", static_cast<double>(latency_us_.size()));
    if (!node_.lockstep()) {
      node_.stat("wake_late", node::percentiles(wake_late_us_));
      node_.stat("state_publish", node::percentiles(publish_us_));
      node_.stat("plant_step", node::percentiles(step_us_));
    }
    node_.stat("stale_commands", static_cast<double>(stale_));
    node_.stat("invalid_commands", static_cast<double>(invalid_));
    node_.stat("loop_wall_s", loop_wall_s_);
    node_.stat("samples_per_s", loop_wall_s_ > 0 ? static_cast<double>(K_) / loop_wall_s_ : 0.0);
    if (!node_.lockstep()) node_.stat("simulator_overruns", static_cast<double>(overruns_));
    node_.stat("safe_state", safe_state_ ? 1.0 : 0.0);
    if (safe_state_) node_.stat("safe_state_sample", static_cast<double>(safe_state_sample_));
    node_.stat("watchdog_tripped", watchdog_tripped_ ? 1.0 : 0.0);
    if (watchdog_tripped_) {
      node_.stat("watchdog_after_s", watchdog_after_s_);
      node_.stat("watchdog_sample", static_cast<double>(watchdog_sample_));
      node_.stat("last_command_sample", static_cast<double>(last_command_sample_));
    }
  }

  node::Node& node_;
  LoopSetup setup_;
  PlantSimulator plant_;
  int m_ = 0;
  std::uint64_t K_ = 0;
  Eigen::VectorXd q1_, dq1_, torque_, zero_;

  std::optional<dds::Writer<DriveState>> states_;
  std::optional<dds::Reader<DriveCommand>> commands_;
  DriveState state_ = dds::make_sample<DriveState>();
  DriveCommand command_ = dds::make_sample<DriveCommand>();

  std::vector<double> latency_us_;
  std::vector<double> wake_late_us_;  // realtime: clock_nanosleep return - t_k
  std::vector<double> publish_us_;    // realtime: measure + write of DriveState k
  std::vector<double> step_us_;       // realtime: PlantSimulator::step
  std::uint64_t stale_ = 0;
  std::uint64_t invalid_ = 0;   // commands of the wrong size or with non-finite torque
  std::uint64_t overruns_ = 0;  // realtime: periods the simulator itself woke > Ts late
  double loop_wall_s_ = 0.0;    // first sample to last
  std::int64_t last_command_ns_ = 0;
  std::uint64_t last_command_sample_ = 0;
  bool watchdog_tripped_ = false;
  bool safe_state_ = false;  // a command without usable control came: zero torque to the end
  std::uint64_t safe_state_sample_ = 0;
  double watchdog_after_s_ = 0.0;
  std::uint64_t watchdog_sample_ = 0;
};

}  // namespace
}  // namespace pgpc

int main(int argc, char** argv) {
  return pgpc::node::run(
      {pgpc::kName, "The simulated robot, owner of the sample clock: DriveCommand k in, "
                    "DriveState k out."},
      argc, argv, [](pgpc::node::Node& node) { return pgpc::PlantProcess(node).run(); });
}
