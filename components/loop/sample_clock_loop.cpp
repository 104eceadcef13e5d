#include "sample_clock_loop.hpp"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "run/loop_pass.hpp"

namespace pgpc::loop {

using ull = unsigned long long;

void SampleClockLoop::configure(const LoopConfig& config, int drive_count, int pose_size) {
  if (drive_count <= 0) throw std::invalid_argument("SampleClockLoop: drive count must be > 0");
  if (pose_size < 0) throw std::invalid_argument("SampleClockLoop: pose size must be >= 0");
  if (config.period_ns <= 0) throw std::invalid_argument("SampleClockLoop: Ts must be > 0");
  if (!config.lockstep && config.command_timeout_ns <= 0) {
    throw std::invalid_argument("SampleClockLoop: command_timeout must be > 0");
  }
  if (config.lockstep && (config.lockstep_timeout_ns <= 0 || config.poll_ns <= 0)) {
    throw std::invalid_argument("SampleClockLoop: lockstep timeout and poll must be > 0");
  }
  if (!(config.command_window > 0.0 && config.command_window <= 1.0)) {
    throw std::invalid_argument("SampleClockLoop: command window must be in (0, 1] Ts");
  }
  config_ = config;
  m_ = drive_count;
  reading_.q1 = Eigen::VectorXd::Zero(m_);
  reading_.dq1 = Eigen::VectorXd::Zero(m_);
  reading_.true_pose = Eigen::VectorXd::Zero(pose_size);
  reading_.valid = true;
  torque_ = Eigen::VectorXd::Zero(m_);
  stats_ = LoopStats();
  const auto K = static_cast<std::size_t>(config.samples);
  stats_.latency_us.reserve(K);
  stats_.wake_late_us.reserve(K);
  stats_.publish_us.reserve(K);
  stats_.step_us.reserve(K);
}

void SampleClockLoop::record(std::vector<double>& v, double value) noexcept {
  if (v.size() < v.capacity()) v.push_back(value);  // never beyond what configure reserved
}

LoopOutcome SampleClockLoop::run(Clock& clock, DriveBackend& backend, LoopPorts& ports) {
  const std::int64_t start = clock.now_ns();
  const LoopOutcome outcome =
      config_.lockstep ? run_lockstep(clock, backend, ports) : run_realtime(clock, backend, ports);
  stats_.wall_s = static_cast<double>(clock.now_ns() - start) * 1e-9;
  return outcome;
}

bool SampleClockLoop::take_commands(std::uint64_t k, std::int64_t stamp_ns, Clock& clock,
                                    DriveBackend& backend, LoopPorts& ports) {
  bool got = false;
  bool skipped = false;
  while (!got && ports.take_command(k, torque_, skipped)) {
    const std::int64_t now = clock.now_ns();
    ++stats_.commands;
    record(stats_.latency_us, static_cast<double>(now - stamp_ns) * 1e-3);
    last_command_ns_ = now;
    stats_.last_command_sample = k;
    if (skipped && !stats_.safe_state) {
      stats_.safe_state = true;
      stats_.safe_state_sample = k;
      char reason[160];
      std::snprintf(reason, sizeof reason,
                    "safe state: no usable control in DriveCommand %llu (allocation skipped): "
                    "%s to the end of the run",
                    static_cast<ull>(k), backend.safe_action());
      ports.fault(reason);
    }
    got = true;
  }
  return got;
}

void SampleClockLoop::trip_watchdog(std::uint64_t k, std::int64_t now_ns, std::int64_t silent_ns,
                                    DriveBackend& backend, LoopPorts& ports) {
  stats_.watchdog_tripped = true;
  stats_.watchdog_after_s = static_cast<double>(silent_ns) * 1e-9;
  stats_.watchdog_sample = k;
  stats_.watchdog_ns = now_ns;
  char reason[160];
  std::snprintf(reason, sizeof reason,
                "watchdog: no valid drive command for %.3f s (command_timeout %.3f s): %s from "
                "sample %llu",
                stats_.watchdog_after_s, static_cast<double>(config_.command_timeout_ns) * 1e-9,
                backend.safe_action(), static_cast<ull>(k));
  ports.fault(reason);
}

void SampleClockLoop::publish_lockstep(std::uint64_t k, Clock& clock, DriveBackend& backend,
                                       LoopPorts& ports) {
  stats_.last_sample = k;
  const std::int64_t woke = clock.now_ns();
  backend.measure(k, woke, reading_);
  stamp_ns_ = clock.now_ns();
  ports.publish_state(k, reading_, stamp_ns_);
}

std::optional<LoopOutcome> SampleClockLoop::begin_lockstep(Clock& clock, DriveBackend& backend,
                                                           LoopPorts& ports) {
  start_ns_ = clock.now_ns();
  if (config_.samples == 0) return LoopOutcome::kCompleted;
  publish_lockstep(0, clock, backend, ports);
  return std::nullopt;
}

std::optional<LoopOutcome> SampleClockLoop::advance_lockstep(Clock& clock, DriveBackend& backend,
                                                             LoopPorts& ports) {
  const std::uint64_t k = stats_.last_sample;
  if (!take_commands(k, stamp_ns_, clock, backend, ports)) return std::nullopt;
  const DriveMode mode = stats_.safe_state ? DriveMode::kSafe : DriveMode::kTorque;
  if (backend.step(k, mode, torque_, kNever) == BackendStatus::kStop) {
    return LoopOutcome::kBackendStopped;
  }
  if (k + 1 >= config_.samples) return LoopOutcome::kCompleted;
  publish_lockstep(k + 1, clock, backend, ports);
  return std::nullopt;
}

void SampleClockLoop::end_lockstep(Clock& clock) noexcept {
  stats_.wall_s = static_cast<double>(clock.now_ns() - start_ns_) * 1e-9;
}

LoopOutcome SampleClockLoop::run_lockstep(Clock& clock, DriveBackend& backend, LoopPorts& ports) {
  std::optional<LoopOutcome> outcome = begin_lockstep(clock, backend, ports);
  while (!outcome) {
    if (clock.stop_requested()) return LoopOutcome::kStopped;
    const std::int64_t left = lockstep_deadline_ns() - clock.now_ns();
    if (left <= 0) return LoopOutcome::kLockstepTimeout;
    if (ports.wait_command(std::min(left, config_.poll_ns)) == LoopPorts::Wait::kReady) {
      outcome = advance_lockstep(clock, backend, ports);
    }
  }
  return *outcome;
}

LoopOutcome SampleClockLoop::run_realtime(Clock& clock, DriveBackend& backend, LoopPorts& ports) {
  const std::int64_t Ts = config_.period_ns;
  const std::int64_t timeout = config_.command_timeout_ns;
  const auto window = static_cast<std::int64_t>(config_.command_window * static_cast<double>(Ts));
  std::int64_t t0 = clock.now_ns() + config_.start_delay_ns;
  last_command_ns_ = t0;
  backend.start(t0);
  for (std::uint64_t k = 0; k < config_.samples; ++k) {
    const LoopPass pass;  // run/loop_pass.hpp
    stats_.last_sample = k;
    std::int64_t t_k = t0 + static_cast<std::int64_t>(k) * Ts;
    if (!clock.sleep_until(t_k)) return LoopOutcome::kStopped;
    const std::int64_t woke = clock.now_ns();
    record(stats_.wake_late_us, static_cast<double>(woke - t_k) * 1e-3);
    if (woke - t_k > Ts) {
      // The owner itself lost real time (the host stalled it): re-anchor instead of racing
      // through the missed periods, and give the controller a fresh command window: its
      // silence during our stall is not its fault. Counted apart.
      ++stats_.overruns;
      t0 += woke - t_k;
      t_k = woke;
      last_command_ns_ = std::max(last_command_ns_, woke);
      backend.on_overrun(woke);
    }
    backend.measure(k, woke, reading_);
    const std::int64_t stamp = clock.now_ns();
    ports.publish_state(k, reading_, stamp);
    record(stats_.publish_us, static_cast<double>(clock.now_ns() - woke) * 1e-3);
    bool got = false;
    std::int64_t now = clock.now_ns();
    for (; !got; now = clock.now_ns()) {
      const std::int64_t until =
          command_wait_end(t_k, window, last_command_ns_, timeout, stats_.watchdog_tripped);
      if (now >= until) break;
      const LoopPorts::Wait waited = ports.wait_command(until - now);
      if (waited == LoopPorts::Wait::kStopped) return LoopOutcome::kStopped;
      if (waited == LoopPorts::Wait::kReady) got = take_commands(k, stamp, clock, backend, ports);
    }
    if (!got) {
      ++stats_.deadline_misses;  // the last command is held
      ports.deadline_miss();
    }
    if (!stats_.watchdog_tripped && watchdog_expired(now, last_command_ns_, timeout)) {
      trip_watchdog(k, now, now - last_command_ns_, backend, ports);
    }
    const DriveMode mode =
        stats_.safe_state || stats_.watchdog_tripped ? DriveMode::kSafe : DriveMode::kTorque;
    const std::int64_t before_step = clock.now_ns();
    const BackendStatus status = backend.step(k, mode, torque_, t_k + Ts);
    record(stats_.step_us, static_cast<double>(clock.now_ns() - before_step) * 1e-3);
    if (status == BackendStatus::kStop) return LoopOutcome::kBackendStopped;
  }
  return LoopOutcome::kCompleted;
}

}  // namespace pgpc::loop
