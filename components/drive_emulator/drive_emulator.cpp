#include "drive_emulator.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "drive_protocol/session.hpp"
#include "log.hpp"

namespace pgpc::emulator {

namespace dp = drive_protocol;
using dp::DecodeStatus;
using dp::DriveState;
using dp::FaultCode;
using dp::FrameType;

const char* to_string(DropReason reason) noexcept {
  switch (reason) {
    case DropReason::kTooShort:
      return "too_short";
    case DropReason::kBadCrc:
      return "crc";
    case DropReason::kBadMagic:
      return "magic";
    case DropReason::kBadVersion:
      return "version";
    case DropReason::kBadType:
      return "type";
    case DropReason::kBadDriveCount:
      return "drive_count";
    case DropReason::kBadSize:
      return "size";
    case DropReason::kNonFinite:
      return "non_finite";
    case DropReason::kOversize:
      return "oversize";
    case DropReason::kUnexpectedType:
      return "unexpected_type";
    case DropReason::kNoSession:
      return "no_session";
    case DropReason::kForeignPeer:
      return "foreign_peer";
    case DropReason::kDuplicate:
      return "duplicate";
    case DropReason::kOutOfSequence:
      return "out_of_sequence";
    case DropReason::kInjected:
      return "injected";
    case DropReason::kBadMac:
      return "mac";
    case DropReason::kNoNonce:
      return "no_nonce";
  }
  return "unknown";
}

namespace {

DropReason reason_of(DecodeStatus s) noexcept {
  switch (s) {
    case DecodeStatus::kTooShort:
      return DropReason::kTooShort;
    case DecodeStatus::kBadCrc:
      return DropReason::kBadCrc;
    case DecodeStatus::kBadMagic:
      return DropReason::kBadMagic;
    case DecodeStatus::kBadVersion:
      return DropReason::kBadVersion;
    case DecodeStatus::kBadType:
      return DropReason::kBadType;
    case DecodeStatus::kBadDriveCount:
      return DropReason::kBadDriveCount;
    case DecodeStatus::kBadSize:
      return DropReason::kBadSize;
    case DecodeStatus::kNonFinite:
    case DecodeStatus::kBadValue:
    case DecodeStatus::kOk:
      break;
  }
  return DropReason::kNonFinite;
}

std::int64_t to_ns(double seconds) noexcept {
  return static_cast<std::int64_t>(std::llround(seconds * 1e9));
}

/// Drive time t is "reached" at sample k when k Ts >= t (half a sample of rounding slack).
bool reached(double at, double now, double Ts) noexcept { return at <= now + 0.5 * Ts; }

}  // namespace

void DriveEmulator::configure(const EmulatorSetup& setup) {
  const RobotModel& model = *setup.model;
  m_ = model.arm_count();
  Ts_ = setup.deploy.Ts;
  plant_.configure(model, setup.plant, Ts_, setup.initial_pose);
  const EmulatorConfig& c = setup.config;
  watchdog_ns_ = to_ns(c.watchdog_timeout);
  link_error_limit_ = c.link_error_limit;
  over_torque_ratio_ = c.over_torque_ratio;
  control_messages_ = c.control_messages;
  robot_name_.fill('\0');
  const std::string& name = model.description().name;
  std::copy_n(name.begin(), std::min(name.size(), robot_name_.size() - 1), robot_name_.begin());

  for (int i = 0; i < m_; ++i) {
    const auto u = static_cast<std::size_t>(i);
    gear_ratio_[u] = model.description().arms[u].gear_ratio;
    torque_limit_[u] = model.description().arms[u].torque_limit;
    drives_[u] = dp::DriveStateMachine();
    drives_[u].power_up();
    logged_state_[u] = drives_[u].state();
  }
  torque_ = Eigen::VectorXd::Zero(m_);
  q1_ = Eigen::VectorXd::Zero(m_);
  dq1_ = Eigen::VectorXd::Zero(m_);
  plant_.measure(q1_, dq1_);  // what a frozen encoder holds if frozen before the first sample

  const FaultInjection& f = c.injection;
  drop_percent_ = f.drop_percent;
  drop_reply_percent_ = f.drop_reply_percent;
  corrupt_percent_ = f.corrupt_crc_percent;
  delay_ns_ = to_ns(f.delay_ms * 1e-3);
  // Independent generators: switching one injection on does not change another's rolls.
  drop_rng_.seed(f.seed);
  reply_drop_rng_.seed(f.seed ^ 0x9E3779B97F4A7C15ull);
  corrupt_rng_.seed(f.seed ^ 0xC2B2AE3D27D4EB4Full);
  pending_ = {};
  std::size_t slot = 0;
  for (const TimedInjection& t : f.timed) {
    pending_[slot++] = PendingInjection{true, t.kind, t.drive, t.at, t.code};
  }
  stats_ = EmulatorStats();
  psk_ = setup.key;
  hello_key_.set(dp::derive_key(psk_, dp::kHelloLabel));
  control_key_.set(dp::derive_key(psk_, dp::kControlLabel));
  active_ = LinkSession();
  proposed_ = LinkSession();
  control_rx_.reset();
  tx_sequence_.reset();
}

bool DriveEmulator::roll(std::mt19937_64& rng, double percent) noexcept {
  if (percent <= 0.0) return false;
  const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;  // [0, 1), 53 bits
  return u * 100.0 < percent;
}

bool DriveEmulator::any_enabled() const noexcept {
  for (int i = 0; i < m_; ++i) {
    if (drives_[static_cast<std::size_t>(i)].torque_enabled()) return true;
  }
  return false;
}

void DriveEmulator::log_transitions(const char* cause) noexcept {
  for (int i = 0; i < m_; ++i) {
    const auto u = static_cast<std::size_t>(i);
    const DriveState now = drives_[u].state();
    if (now == logged_state_[u]) continue;
    if (now == DriveState::kFault) ++stats_.drive_faults;
    log_line("drive %d: %s -> %s (%s; fault code 0x%04X %s)", i, dp::to_string(logged_state_[u]),
             dp::to_string(now), cause, static_cast<unsigned>(drives_[u].fault_code()),
             dp::to_string(drives_[u].fault_code()));
    logged_state_[u] = now;
  }
}

void DriveEmulator::stop_all(FaultCode reason) noexcept {
  for (int i = 0; i < m_; ++i) drives_[static_cast<std::size_t>(i)].stop(reason);
  log_transitions(dp::to_string(reason));
}

void DriveEmulator::raise_fault(int drive, FaultCode code, const char* why) noexcept {
  drives_[static_cast<std::size_t>(drive)].fault(code);
  log_transitions(why);
}

void DriveEmulator::freeze_encoder(int drive) noexcept {
  const auto u = static_cast<std::size_t>(drive);
  if (!frozen_[u]) {
    frozen_[u] = true;
    frozen_position_[u] = q1_(drive);
    log_line("drive %d: encoder frozen at %.6f rad (injected)", drive, frozen_position_[u]);
  }
}

void DriveEmulator::count_oversize() noexcept {
  ++stats_.datagrams;
  drop(DropReason::kOversize);
}

Outgoing DriveEmulator::drop(DropReason reason) noexcept {
  ++stats_.dropped[static_cast<std::size_t>(reason)];
  return Outgoing{};
}

std::int64_t DriveEmulator::watchdog_deadline_ns() const noexcept {
  return any_enabled() ? last_valid_ns_ + watchdog_ns_ : std::numeric_limits<std::int64_t>::max();
}

void DriveEmulator::tick(std::int64_t now_ns) noexcept {
  if (any_enabled() && now_ns - last_valid_ns_ > watchdog_ns_) {
    ++stats_.watchdog_trips;
    log_line(
        "watchdog: no valid target frame for %.1f ms (timeout %.1f ms): quick stop on every "
        "drive",
        static_cast<double>(now_ns - last_valid_ns_) * 1e-6,
        static_cast<double>(watchdog_ns_) * 1e-6);
    stop_all(FaultCode::kWatchdogTimeout);
  }
}

Outgoing DriveEmulator::handle(const std::uint8_t* data, std::size_t size, const dp::Endpoint& from,
                               std::int64_t now_ns, std::uint8_t* out,
                               std::size_t capacity) noexcept {
  ++stats_.datagrams;
  tick(now_ns);  // a frame after a long silence must not be applied as if the link were fine
  dp::FrameHeader header;
  const DecodeStatus s = dp::decode_header(data, size, header);
  const bool from_peer = active_.open && from == active_.peer;
  if (s != DecodeStatus::kOk) {
    // Only the session's peer can fault the drives with a burst of bad datagrams: anyone else's
    // are dropped and counted, nothing more.
    if (!from_peer) return drop(reason_of(s));
    ++consecutive_invalid_;
    if (link_error_limit_ > 0 && consecutive_invalid_ >= link_error_limit_ && any_enabled()) {
      ++stats_.link_error_trips;
      log_line("link: %d consecutive invalid frames (last: %s): fault on every drive",
               consecutive_invalid_, dp::to_string(s));
      for (int i = 0; i < m_; ++i)
        drives_[static_cast<std::size_t>(i)].fault(FaultCode::kLinkErrors);
      log_transitions("link_errors");
    }
    return drop(reason_of(s));
  }
  if (from_peer) consecutive_invalid_ = 0;
  switch (header.type) {
    case FrameType::kTarget:
      return on_target(data, size, from, now_ns, out, capacity);
    case FrameType::kIdentityRequest:
      return on_identity(data, size, from, now_ns, out, capacity);
    case FrameType::kControl:
      return on_control(data, size, from, now_ns, out, capacity);
    case FrameType::kActual:
    case FrameType::kIdentityReply:
    case FrameType::kControlReply:
      break;
  }
  return drop(DropReason::kUnexpectedType);
}

Outgoing DriveEmulator::on_identity(const std::uint8_t* data, std::size_t size,
                                    const dp::Endpoint& from, std::int64_t now_ns,
                                    std::uint8_t* out, std::size_t capacity) noexcept {
  dp::IdentityRequest request;
  if (dp::decode(data, size, request) != DecodeStatus::kOk) return drop(DropReason::kBadType);
  if (!dp::verify_mac(hello_key_, data, size)) return drop(DropReason::kBadMac);
  ++stats_.identity_requests;
  dp::IdentityReply reply;
  if (!dp::make_nonce(reply.nonce)) return drop(DropReason::kNoNonce);
  // A proposal only: the active session (if any) and the drives are left as they are until a
  // frame proves that the sender holds the new session key.
  proposed_.open = true;
  proposed_.peer = from;
  proposed_.key.set(dp::derive_session_key(psk_, request.nonce, reply.nonce));
  proposed_.rx.reset();

  reply.sequence = request.sequence;
  reply.sample = plant_.sample();
  reply.version_major = kVersionMajor;
  reply.version_minor = kVersionMinor;
  reply.version_patch = kVersionPatch;
  reply.sample_time = Ts_;
  reply.watchdog_timeout = static_cast<double>(watchdog_ns_) * 1e-9;
  reply.robot_name = robot_name_;
  reply.drive_count = m_;
  for (int i = 0; i < m_; ++i) {
    const auto u = static_cast<std::size_t>(i);
    reply.drives[u] = dp::DriveIdentity{gear_ratio_[u], torque_limit_[u]};
  }
  const std::size_t n = dp::encode(reply, out, capacity);
  if (n == 0) return Outgoing{};
  dp::seal(proposed_.key, out, n);
  return Outgoing{n, from, now_ns};
}

void DriveEmulator::confirm_proposed() noexcept {
  if (any_enabled()) {
    ++stats_.session_restart_stops;
    log_line("new session confirmed by %s while drives are enabled: quick stop on every drive",
             proposed_.peer.to_string().c_str());
    stop_all(FaultCode::kSessionRestart);
  }
  if (!active_.open || proposed_.peer != active_.peer) {
    log_line("session opened by %s", proposed_.peer.to_string().c_str());
  }
  active_ = proposed_;
  active_.rx.reset();
  proposed_ = LinkSession();
  consecutive_invalid_ = 0;
  ++stats_.sessions;
}

dp::ControlResult DriveEmulator::apply_control(const dp::ControlMessage& c) noexcept {
  using dp::ControlOp;
  using dp::ControlResult;
  const bool needs_drive = c.op == ControlOp::kFreezeEncoder ||
                           c.op == ControlOp::kReleaseEncoder || c.op == ControlOp::kRaiseFault;
  if (needs_drive && c.drive >= m_) return ControlResult::kBadDrive;
  const int drive = c.drive;
  const auto percent_ok = [](double v) { return v >= 0.0 && v <= 100.0; };
  switch (c.op) {
    case ControlOp::kSetDropPercent:
      if (!percent_ok(c.value)) return ControlResult::kBadValue;
      drop_percent_ = c.value;
      break;
    case ControlOp::kSetDropReplyPercent:
      if (!percent_ok(c.value)) return ControlResult::kBadValue;
      drop_reply_percent_ = c.value;
      break;
    case ControlOp::kSetCorruptPercent:
      if (!percent_ok(c.value)) return ControlResult::kBadValue;
      corrupt_percent_ = c.value;
      break;
    case ControlOp::kSetDelay:
      if (!(c.value >= 0.0 && c.value <= kMaxDelayMs)) return ControlResult::kBadValue;
      delay_ns_ = to_ns(c.value * 1e-3);
      break;
    case ControlOp::kFreezeEncoder:
      freeze_encoder(drive);
      break;
    case ControlOp::kReleaseEncoder:
      frozen_[static_cast<std::size_t>(drive)] = false;
      break;
    case ControlOp::kRaiseFault: {
      if (c.fault_code != 0 && !dp::is_known_fault_code(c.fault_code)) {
        return ControlResult::kBadValue;
      }
      if (!(c.value >= 0.0)) return ControlResult::kBadValue;
      const FaultCode code =
          c.fault_code == 0 ? FaultCode::kInjected : static_cast<FaultCode>(c.fault_code);
      if (reached(c.value, plant_.time(), Ts_)) {
        raise_fault(drive, code, "injected by control message");
        break;
      }
      for (PendingInjection& p : pending_) {
        if (!p.active) {
          p = PendingInjection{true, TimedInjection::Kind::kRaiseFault, drive, c.value, code};
          return ControlResult::kOk;
        }
      }
      return ControlResult::kFull;
    }
    case ControlOp::kClearInjections:
      drop_percent_ = drop_reply_percent_ = corrupt_percent_ = 0.0;
      delay_ns_ = 0;
      frozen_ = {};
      pending_ = {};
      break;
    default:
      return ControlResult::kUnknownOp;
  }
  return ControlResult::kOk;
}

Outgoing DriveEmulator::on_control(const std::uint8_t* data, std::size_t size,
                                   const dp::Endpoint& from, std::int64_t now_ns, std::uint8_t* out,
                                   std::size_t capacity) noexcept {
  dp::ControlMessage c;
  FrameType type = FrameType::kControl;
  const DecodeStatus s = dp::decode(data, size, c, type);
  if (s == DecodeStatus::kNonFinite) return drop(DropReason::kNonFinite);
  if (s != DecodeStatus::kOk) return drop(DropReason::kBadType);
  if (!dp::verify_mac(control_key_, data, size)) return drop(DropReason::kBadMac);
  const dp::SequenceVerdict verdict = control_rx_.check(c.sequence);
  if (verdict == dp::SequenceVerdict::kDuplicate) return drop(DropReason::kDuplicate);
  if (verdict == dp::SequenceVerdict::kStale) return drop(DropReason::kOutOfSequence);
  ++stats_.control_messages;
  dp::ControlMessage reply = c;
  reply.result = control_messages_ ? apply_control(c) : dp::ControlResult::kRefused;
  log_line("control from %s: %s drive %u code 0x%04X value %g -> %s", from.to_string().c_str(),
           dp::to_string(c.op), static_cast<unsigned>(c.drive), static_cast<unsigned>(c.fault_code),
           c.value, dp::to_string(reply.result));
  const std::size_t n = dp::encode(reply, FrameType::kControlReply, out, capacity);
  if (n > 0) dp::seal(control_key_, out, n);
  return Outgoing{n, from, now_ns};
}

Outgoing DriveEmulator::on_target(const std::uint8_t* data, std::size_t size,
                                  const dp::Endpoint& from, std::int64_t now_ns, std::uint8_t* out,
                                  std::size_t capacity) noexcept {
  if (!active_.open && !proposed_.open) return drop(DropReason::kNoSession);
  // The session the frame belongs to: the active one, or the pending one it confirms.
  const bool from_active = active_.open && from == active_.peer;
  const bool from_pending = proposed_.open && from == proposed_.peer;
  if (!from_active && !from_pending) return drop(DropReason::kForeignPeer);
  const bool current = from_active && dp::verify_mac(active_.key, data, size);
  const bool confirms = !current && from_pending && dp::verify_mac(proposed_.key, data, size);
  if (!current && !confirms) {
    // The active session's own frame from another address (a replay from elsewhere: the
    // sender also proposed a session) is foreign; anything else is a forgery.
    if (active_.open && !from_active && dp::verify_mac(active_.key, data, size)) {
      return drop(DropReason::kForeignPeer);
    }
    return drop(DropReason::kBadMac);
  }
  dp::TargetFrame frame;
  const DecodeStatus s = dp::decode(data, size, frame);
  if (s == DecodeStatus::kNonFinite) return drop(DropReason::kNonFinite);
  if (s != DecodeStatus::kOk) return drop(DropReason::kBadType);
  if (frame.drive_count != m_) return drop(DropReason::kBadDriveCount);
  // A frame lost on the wire: the drives never see it, so it touches neither the sequence
  // check nor the watchdog.
  if (roll(drop_rng_, drop_percent_)) return drop(DropReason::kInjected);
  if (confirms) confirm_proposed();
  dp::SequenceChecker& rx = active_.rx;
  const std::uint64_t lost_before = rx.lost();
  const dp::SequenceVerdict verdict = rx.check(frame.sequence);
  if (verdict == dp::SequenceVerdict::kDuplicate) return drop(DropReason::kDuplicate);
  if (verdict == dp::SequenceVerdict::kStale) return drop(DropReason::kOutOfSequence);
  stats_.sequence_gap_frames += rx.lost() - lost_before;
  last_valid_ns_ = now_ns;
  ++stats_.target_frames;

  run_sample(frame);

  dp::ActualFrame actual;
  actual.sequence = tx_sequence_.next();
  actual.sample = frame.sample;
  actual.answered_sequence = frame.sequence;
  // Frames lost on purpose "on the wire" never reached the drives: not theirs to count.
  const std::uint64_t rx_errors = stats_.dropped_total() - stats_.count(DropReason::kInjected);
  actual.rx_errors = static_cast<std::uint32_t>(
      std::min<std::uint64_t>(rx_errors, std::numeric_limits<std::uint32_t>::max()));
  actual.drive_sample = plant_.sample();
  actual.drive_count = m_;
  const DriveVector& applied = plant_.applied_torque();
  for (int i = 0; i < m_; ++i) {
    const auto u = static_cast<std::size_t>(i);
    dp::DriveActual& d = actual.drives[u];
    d.statusword = drives_[u].statusword(limited_[u]);
    d.state = drives_[u].state();
    d.fault_code = drives_[u].fault_code();
    d.position = q1_(i);
    d.velocity = dq1_(i);
    d.torque = applied(i);
  }
  const std::size_t n = dp::encode(actual, out, capacity);
  ++stats_.actual_frames;
  if (n == 0) return Outgoing{};
  dp::seal(active_.key, out, n);
  if (roll(reply_drop_rng_, drop_reply_percent_)) {
    ++stats_.replies_dropped;
    return Outgoing{};
  }
  if (roll(corrupt_rng_, corrupt_percent_)) {
    out[n - 1] ^= 0xFFu;  // the CRC's last byte: the frame no longer checks
    ++stats_.replies_corrupted;
  }
  if (delay_ns_ > 0) ++stats_.replies_delayed;
  return Outgoing{n, from, now_ns + delay_ns_};
}

void DriveEmulator::run_due_injections() noexcept {
  const double now = plant_.time();
  for (PendingInjection& p : pending_) {
    if (!p.active || !reached(p.at, now, Ts_)) continue;
    p.active = false;
    if (p.kind == TimedInjection::Kind::kFreezeEncoder) {
      freeze_encoder(p.drive);
    } else {
      raise_fault(p.drive, p.code, "injected at its time");
    }
  }
}

void DriveEmulator::run_sample(const dp::TargetFrame& frame) noexcept {
  run_due_injections();
  for (int i = 0; i < m_; ++i) {
    drives_[static_cast<std::size_t>(i)].apply(
        frame.drives[static_cast<std::size_t>(i)].controlword);
  }
  log_transitions("controlword");

  for (int i = 0; i < m_; ++i) {
    const auto u = static_cast<std::size_t>(i);
    limited_[u] = false;
    torque_(i) = 0.0;
    if (!drives_[u].torque_enabled()) continue;
    const double request = frame.drives[u].torque;
    const double limit = torque_limit_[u];
    if (std::abs(request) > over_torque_ratio_ * limit) {
      log_line("drive %d: target torque %.4g N m beyond %.3g x the limit %.4g N m", i, request,
               over_torque_ratio_, limit);
      raise_fault(i, FaultCode::kOverTorqueRequest, "over-torque request");
      continue;
    }
    limited_[u] = std::abs(request) > limit;
    if (limited_[u]) ++stats_.torque_limited;
    torque_(i) = std::clamp(request, -limit, limit);
  }

  const PlantStatus status = plant_.step(torque_);
  if (status == PlantStatus::kNonFinite) {
    ++stats_.plant_non_finite;
    for (int i = 0; i < m_; ++i) drives_[static_cast<std::size_t>(i)].fault(FaultCode::kInternal);
    log_transitions("plant model: non-finite state");
  } else if (status == PlantStatus::kConstraintDrift) {
    ++stats_.plant_constraint_drift;
  }
  plant_.measure(q1_, dq1_);
  for (int i = 0; i < m_; ++i) {
    const auto u = static_cast<std::size_t>(i);
    if (frozen_[u]) {
      q1_(i) = frozen_position_[u];  // a stuck encoder: the count holds, its rate reads 0
      dq1_(i) = 0.0;
    }
  }
}

}  // namespace pgpc::emulator
