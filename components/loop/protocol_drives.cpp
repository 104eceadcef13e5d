#include "protocol_drives.hpp"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <system_error>

#include "config/config_node.hpp"
#include "drive_protocol/fault_codes.hpp"

namespace pgpc::loop {

namespace dp = drive_protocol;
using ull = unsigned long long;

namespace {

constexpr std::int64_t kAuxTimeout = 100000000;  // 0.1 s: an exchange outside the cycle

std::int64_t to_ns(double s) { return static_cast<std::int64_t>(std::llround(s * 1e9)); }

std::string hex(std::uint16_t code) {
  char text[16];
  std::snprintf(text, sizeof text, "0x%04X", static_cast<unsigned>(code));
  return text;
}

}  // namespace

void ProtocolDrives::open(const BridgeConfig& config, const dp::ExpectedDrives& expected,
                          Clock& clock, FaultSink& faults) {
  config_ = config;
  expected_ = expected;
  clock_ = &clock;
  faults_ = &faults;
  Ts_ = to_ns(expected.sample_time);
  link_timeout_ = to_ns(config.link_timeout);
  dp::Endpoint drives, local;
  dp::parse_endpoint(config.drives, drives);  // validated by load_bridge_config
  dp::parse_endpoint(config.local, local);
  client_.configure(drives, expected.drive_count, config.key);
  try {
    link_.open(local);
  } catch (const std::system_error& e) {
    throw LinkError(std::string("link: ") + e.what());
  }
}

void ProtocolDrives::send_target(std::uint64_t k, std::uint16_t controlword,
                                 const double* torque) noexcept {
  const std::size_t n = client_.target(k, controlword, torque, tx_.data(), tx_.size());
  client_.count_send(link_.send_to(client_.drives_endpoint(), tx_.data(), n) ==
                     dp::SocketStatus::kOk);
}

/// Receives until the actual frame answering sample k arrives (true) or until_ns passes.
bool ProtocolDrives::receive_actual(std::uint64_t k, std::int64_t until_ns) noexcept {
  (void)k;  // the client awaits the answer to the last target frame sent, which is k's
  for (;;) {
    const std::int64_t left = until_ns - clock_->now_ns();
    if (left <= 0) return false;
    std::size_t size = 0;
    dp::Endpoint from;
    const dp::SocketStatus s =
        link_.receive(rx_.data(), rx_.size(), size, from, std::chrono::nanoseconds(left));
    if (s == dp::SocketStatus::kTimeout) return false;
    if (s == dp::SocketStatus::kInterrupted) {
      if (clock_->stop_requested()) return false;
      continue;
    }
    if (s != dp::SocketStatus::kOk) {
      client_.count_receive_error();
      continue;
    }
    if (client_.receive(rx_.data(), size, from) == dp::Received::kActual) {
      last_actual_ns_ = clock_->now_ns();
      return true;
    }
  }
}

bool ProtocolDrives::exchange(std::uint16_t controlword, std::int64_t timeout_ns) noexcept {
  const std::uint64_t k = aux_sample_++;
  send_target(k, controlword, nullptr);
  return receive_actual(k, clock_->now_ns() + timeout_ns);
}

void ProtocolDrives::handshake(const std::string& against) {
  const std::int64_t deadline = clock_->now_ns() + to_ns(config_.handshake_timeout);
  bool got = false;
  while (!got && clock_->now_ns() < deadline) {
    if (clock_->stop_requested()) throw LinkError("stopped during the handshake");
    const std::size_t n = client_.identity_request(tx_.data(), tx_.size());
    if (n == 0) throw LinkError("handshake: the system gave no random nonce (RAND_bytes)");
    client_.count_send(link_.send_to(client_.drives_endpoint(), tx_.data(), n) ==
                       dp::SocketStatus::kOk);
    const std::int64_t until = std::min(deadline, clock_->now_ns() + kAuxTimeout);
    for (std::int64_t left = until - clock_->now_ns(); !got && left > 0;
         left = until - clock_->now_ns()) {
      std::size_t size = 0;
      dp::Endpoint from;
      if (link_.receive(rx_.data(), rx_.size(), size, from, std::chrono::nanoseconds(left)) ==
          dp::SocketStatus::kOk) {
        got = client_.receive(rx_.data(), size, from) == dp::Received::kIdentity;
      }
    }
  }
  if (!got) {
    throw LinkError("handshake: no identity reply from the drives at " + config_.drives +
                    " within " + std::to_string(config_.handshake_timeout) + " s (" +
                    config_.source + ": drives)");
  }
  const dp::IdentityReply& reply = client_.identity();
  const std::string mismatch = dp::identity_mismatch(reply, expected_);
  if (!mismatch.empty()) throw ConfigError("handshake: " + mismatch + against);
  // The drives' state: one exchange with "shutdown" (no torque, no watchdog armed).
  bool answered = false;
  for (int attempt = 0; attempt < 5 && !answered; ++attempt) {
    answered = exchange(dp::controlword::kShutdown, kAuxTimeout);
  }
  if (!answered) {
    throw LinkError("handshake: the drives did not answer 5 target frames (0.1 s each)");
  }
  const int i = client_.first_with_fault();
  if (i >= 0) {
    const dp::DriveActual& d = client_.drive(i);
    throw LinkError("drive " + std::to_string(i) + " (0-based) reports " + dp::to_string(d.state) +
                    " with fault code " + hex(static_cast<std::uint16_t>(d.fault_code)) + " (" +
                    dp::to_string(d.fault_code) +
                    ") at start: refusing to run; reset the drive first");
  }
}

std::string ProtocolDrives::drive_states() const {
  std::string states;
  for (int i = 0; i < client_.drive_count(); ++i) {
    states += std::string(i ? ", " : "") + dp::to_string(client_.drive(i).state);
  }
  return states;
}

void ProtocolDrives::enable() {
  const std::int64_t deadline = clock_->now_ns() + to_ns(config_.handshake_timeout);
  while (!client_.all_in(dp::DriveState::kOperationEnabled)) {
    if (clock_->stop_requested()) throw LinkError("stopped while enabling the drives");
    if (clock_->now_ns() > deadline) {
      throw LinkError("enable: the drives did not reach operation-enabled within " +
                      std::to_string(config_.handshake_timeout) + " s (states: " + drive_states() +
                      ")");
    }
    const int i = client_.first_in_fault();
    if (i >= 0) {
      throw LinkError("enable: drive " + std::to_string(i) + " (0-based) in fault, code " +
                      hex(static_cast<std::uint16_t>(client_.drive(i).fault_code)));
    }
    exchange(client_.bring_up_controlword(), Ts_);
  }
  enabled_ = true;
}

bool ProtocolDrives::disable() noexcept {
  if (!link_.is_open() || !enabled_) return disabled_cleanly_;
  const bool shutdown = exchange(dp::controlword::kShutdown, kAuxTimeout);
  const bool disabled = exchange(dp::controlword::kDisableVoltage, kAuxTimeout);
  enabled_ = false;
  bool off = shutdown && disabled;
  for (int i = 0; off && i < client_.drive_count(); ++i) {
    const dp::DriveState s = client_.drive(i).state;
    off = s == dp::DriveState::kSwitchOnDisabled || s == dp::DriveState::kFault;
  }
  disabled_cleanly_ = off;
  return off;
}

void ProtocolDrives::start(std::int64_t t0_ns) noexcept {
  // The drives were enabled by the last exchange: that answer is sample 0's state.
  last_actual_ns_ = t0_ns;
  fresh_ = true;
}

void ProtocolDrives::on_overrun(std::int64_t now_ns) noexcept {
  // The link gets a fresh window too (the drives' own watchdog may have tripped meanwhile:
  // then the next answer shows it, and the run stops on it).
  last_actual_ns_ = std::max(last_actual_ns_, now_ns);
}

void ProtocolDrives::measure(std::uint64_t k, std::int64_t now_ns, DriveReading& out) noexcept {
  // An answer that missed t_k (a late command, a busy host): a short grace before state k goes
  // out invalid. A still later one is dropped in the next receive (dropped_late).
  if (!fresh_ && k > 0) fresh_ = receive_actual(k - 1, now_ns + Ts_ / 10);
  bool enabled = true;
  for (int i = 0; i < client_.drive_count(); ++i) {
    const dp::DriveActual& d = client_.drive(i);
    out.q1(i) = d.position;
    out.dq1(i) = d.velocity;
    enabled = enabled && d.state == dp::DriveState::kOperationEnabled;
  }
  out.valid = fresh_ && enabled && !link_lost_;
  if (!out.valid) ++invalid_states_;
}

BackendStatus ProtocolDrives::step(std::uint64_t k, DriveMode mode,
                                   const Eigen::Ref<const Eigen::VectorXd>& torque,
                                   std::int64_t until_ns) noexcept {
  const bool stop = mode == DriveMode::kSafe || link_lost_;
  for (int i = 0; i < client_.drive_count(); ++i) {
    const auto u = static_cast<std::size_t>(i);
    const double limit = expected_.torque_limit[u];
    torque_[u] = std::clamp(torque(i), -limit, limit);
    if (!stop && torque_[u] != torque(i)) ++clamped_;
  }
  send_target(k, stop ? dp::controlword::kQuickStop : dp::controlword::kEnableOperation,
              stop ? nullptr : torque_.data());
  fresh_ = receive_actual(k, until_ns);
  if (!fresh_) ++missing_actual_;  // (an answer caught in the grace above counts here too)
  const std::int64_t silent = clock_->now_ns() - last_actual_ns_;
  if (!link_lost_ && silent > link_timeout_) {
    char why[128];
    std::snprintf(why, sizeof why, "no valid actual frame for %.6f s (link_timeout %.6f s)",
                  static_cast<double>(silent) * 1e-9, config_.link_timeout);
    trip_link(k, why);
  }
  const int errors = client_.counters().consecutive_errors;
  if (!link_lost_ && config_.max_consecutive_link_errors > 0 &&
      errors >= config_.max_consecutive_link_errors) {
    char why[64];
    std::snprintf(why, sizeof why, "%d invalid datagrams in a row", errors);
    trip_link(k, why);
  }
  if (fresh_ && !stop && check_drives(k)) {
    exchange(dp::controlword::kQuickStop, Ts_);  // quick stop on every drive, then the run stops
    return BackendStatus::kStop;
  }
  return BackendStatus::kOk;
}

bool ProtocolDrives::check_drives(std::uint64_t k) noexcept {
  const int i = client_.first_not_running();
  if (i < 0) return false;
  const dp::DriveActual& d = client_.drive(i);
  const auto code = static_cast<std::uint16_t>(d.fault_code);
  drive_fault_ = true;
  drive_fault_index_ = i;
  drive_fault_code_ = code;
  drive_fault_sample_ = k;
  char reason[256];
  std::snprintf(reason, sizeof reason,
                "drive %d (0-based) %s: fault code 0x%04X (%s), state %s at sample %llu: quick "
                "stop on every drive",
                i, d.state == dp::DriveState::kFault ? "fault" : "stopped",
                static_cast<unsigned>(code), dp::to_string(d.fault_code), dp::to_string(d.state),
                static_cast<ull>(k));
  fault(reason);
  return true;
}

void ProtocolDrives::trip_link(std::uint64_t k, const char* why) noexcept {
  link_lost_ = true;
  link_sample_ = k;
  char reason[256];
  std::snprintf(reason, sizeof reason,
                "link: %s at sample %llu: DriveState invalid from here, quick stop on every drive",
                why, static_cast<ull>(k));
  fault(reason);
}

void ProtocolDrives::fault(const char* reason) noexcept {
  try {
    faults_->fault(reason);
  } catch (...) {
    // FAULT could not be published (the status writer failed): the run still stops on it.
  }
}

void ProtocolDrives::report(const StatFn& stat) const {
  const dp::DriveClientCounters& c = client_.counters();
  stat("torque_clamped", static_cast<double>(clamped_));
  stat("frames_sent", static_cast<double>(c.frames_sent));
  stat("send_errors", static_cast<double>(c.send_errors));
  stat("datagrams_received", static_cast<double>(c.datagrams));
  stat("actual_frames_accepted", static_cast<double>(c.actual_accepted));
  stat("actual_frames_missing", static_cast<double>(missing_actual_));
  stat("dropped_crc", static_cast<double>(c.dropped_crc));
  stat("dropped_invalid", static_cast<double>(c.dropped_invalid));
  stat("dropped_duplicate", static_cast<double>(c.dropped_duplicate));
  stat("dropped_out_of_sequence", static_cast<double>(c.dropped_out_of_sequence));
  stat("dropped_late", static_cast<double>(c.dropped_late));
  stat("dropped_foreign", static_cast<double>(c.dropped_foreign));
  stat("dropped_unexpected", static_cast<double>(c.dropped_unexpected));
  stat("dropped_bad_mac", static_cast<double>(c.dropped_bad_mac));
  stat("sequence_gaps_lost", static_cast<double>(client_.sequence_gaps_lost()));
  stat("receive_errors", static_cast<double>(c.receive_errors));
  stat("invalid_states_published", static_cast<double>(invalid_states_));
  stat("shutdown_clean", disabled_cleanly_ ? 1.0 : 0.0);
  stat("link_lost", link_lost_ ? 1.0 : 0.0);
  if (link_lost_) stat("link_lost_sample", static_cast<double>(link_sample_));
  stat("drive_fault", drive_fault_ ? 1.0 : 0.0);
  if (drive_fault_) {
    stat("drive_fault_drive", drive_fault_index_);
    stat("drive_fault_code", drive_fault_code_);
    stat("drive_fault_sample", static_cast<double>(drive_fault_sample_));
  }
  for (int i = 0; i < client_.drive_count(); ++i) {
    stat("final_state_drive_" + std::to_string(i), static_cast<double>(client_.drive(i).state));
    stat("final_code_drive_" + std::to_string(i), static_cast<double>(client_.drive(i).fault_code));
  }
}

}  // namespace pgpc::loop
