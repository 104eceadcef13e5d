#pragma once
// The drive emulator's core: m drives (one per arm) with the state machine of the protocol,
// on the plant model of pgpc_core, behind the frames of pgpc_drive_protocol. No I/O: the
// server (emulator_server.hpp) hands it datagrams with their arrival time and sends what it
// returns, so tests can drive it with any clock.
//
// Ports (one target frame in, one actual frame out; units at the joint):
//   in   TargetFrame   controlword per drive, target torque [N m]; sample k of the bridge
//   out  ActualFrame   statusword, state, fault code, encoder angle [rad] and velocity [rad/s]
//                      (PlantSimulator::measure after the step), applied torque [N m]
//   in   IdentityRequest -> out IdentityReply (proposes a session; sealed with the hello key)
//   in   ControlMessage  -> out ControlMessage (kControlReply): fault injection, sealed with
//        the control key, off unless the config enables it
//
// Sessions (drive_protocol/README.md, "Session and MAC"): a valid identity request (its MAC
// under the hello key) makes a PENDING session with a fresh nonce and its session key; it
// changes nothing else (an old request replayed by anyone neither stops the drives nor
// displaces the bridge). The pending session becomes the active one at its first target frame
// that carries a valid MAC under its key, from its peer; if drives were enabled then, they
// quick-stop (session_restart). Target frames are accepted only from the active session's
// peer with a valid MAC and a fresh sequence number; others are dropped and counted (foreign
// peer, bad MAC, duplicate, out of sequence). Invalid datagrams count towards
// link_error_limit only when they come from the active session's peer.
//
// Every accepted target frame runs one sample Ts of the plant: with the target torque on the
// drives that are operation-enabled and zero torque on every other drive (quick-stop-active
// included: see README.md), so emulated time is the count of accepted target frames times Ts.
// handle() and tick() are noexcept and allocate nothing in the cyclic exchange (the event log
// lines on state changes aside).

#include <array>
#include <cstddef>
#include <cstdint>
#include <random>

#include "drive_protocol/drive_state_machine.hpp"
#include "drive_protocol/frames.hpp"
#include "drive_protocol/sequence.hpp"
#include "drive_protocol/udp_socket.hpp"
#include "emulator_config.hpp"
#include "sim/plant_simulator.hpp"

namespace pgpc::emulator {

inline constexpr std::uint16_t kVersionMajor = 0, kVersionMinor = 1, kVersionPatch = 0;

/// Why a datagram was dropped (never applied). Counted in EmulatorStats::dropped.
enum class DropReason : std::uint8_t {
  kTooShort,
  kBadCrc,
  kBadMagic,
  kBadVersion,
  kBadType,        ///< unknown type
  kBadDriveCount,  ///< header count invalid, or a target frame for another number of drives
  kBadSize,
  kNonFinite,       ///< a target torque (or control value) is NaN or infinite
  kOversize,        ///< larger than any frame of the protocol (truncated by the socket)
  kUnexpectedType,  ///< a valid frame of a type the drives do not take (actual, replies)
  kNoSession,       ///< a target frame before any identity request
  kForeignPeer,     ///< a target frame from another address than the session's
  kDuplicate,       ///< sequence equal to the last accepted
  kOutOfSequence,   ///< sequence older than the last accepted
  kInjected,        ///< lost on purpose (fault_injection.drop_percent)
  kBadMac,          ///< a MAC that does not verify under the key it needs (forged or stale)
  kNoNonce,         ///< the system gave no random nonce for an identity reply
};
inline constexpr int kDropReasonCount = 17;
const char* to_string(DropReason reason) noexcept;

struct EmulatorStats {
  std::uint64_t datagrams = 0;          ///< every datagram received
  std::uint64_t target_frames = 0;      ///< accepted and run (= plant samples)
  std::uint64_t actual_frames = 0;      ///< answers built (before reply injections)
  std::uint64_t identity_requests = 0;  ///< with a valid MAC (each made a pending session)
  std::uint64_t sessions = 0;           ///< pending sessions that became the active one
  std::uint64_t control_messages = 0;
  std::array<std::uint64_t, kDropReasonCount> dropped{};
  std::uint64_t sequence_gap_frames = 0;  ///< target frames missing in sequence gaps
  std::uint64_t replies_dropped = 0;      ///< injected
  std::uint64_t replies_corrupted = 0;    ///< injected
  std::uint64_t replies_delayed = 0;      ///< injected
  std::uint64_t watchdog_trips = 0;
  std::uint64_t link_error_trips = 0;
  std::uint64_t session_restart_stops = 0;
  std::uint64_t drive_faults = 0;    ///< drive transitions into fault, any reason
  std::uint64_t torque_limited = 0;  ///< drive-samples whose torque was clamped
  std::uint64_t plant_non_finite = 0;
  std::uint64_t plant_constraint_drift = 0;

  std::uint64_t dropped_total() const noexcept {
    std::uint64_t n = 0;
    for (std::uint64_t d : dropped) n += d;
    return n;
  }
  std::uint64_t count(DropReason r) const noexcept { return dropped[static_cast<std::size_t>(r)]; }
};

/// What handle() asks the server to send.
struct Outgoing {
  std::size_t size = 0;  ///< 0: nothing to send
  drive_protocol::Endpoint to;
  std::int64_t send_at_ns = 0;  ///< not before this time (delay injection)
};

class DriveEmulator {
 public:
  /// Sets up the plant (with_drives profile, at rest at setup.initial_pose) and powers the
  /// drives up (switch-on-disabled). Allocates; throws ConfigError / std::invalid_argument.
  void configure(const EmulatorSetup& setup);

  /// One datagram that arrived at now_ns (CLOCK_MONOTONIC or any clock of the caller's). The
  /// answer, if any, is written into out (capacity >= kMaxFrameSize) and described by the
  /// return value.
  Outgoing handle(const std::uint8_t* data, std::size_t size, const drive_protocol::Endpoint& from,
                  std::int64_t now_ns, std::uint8_t* out, std::size_t capacity) noexcept;
  /// A datagram the socket had to truncate (larger than any frame).
  void count_oversize() noexcept;

  /// Watchdog: no accepted target frame for watchdog_timeout while a drive is
  /// operation-enabled -> every drive quick-stops with fault code watchdog_timeout.
  void tick(std::int64_t now_ns) noexcept;
  /// When tick() must run next at the latest (INT64_MAX while no drive is enabled).
  std::int64_t watchdog_deadline_ns() const noexcept;

  const EmulatorStats& stats() const noexcept { return stats_; }
  const PlantSimulator& plant() const noexcept { return plant_; }
  const drive_protocol::DriveStateMachine& drive(int i) const noexcept {
    return drives_[static_cast<std::size_t>(i)];
  }
  int drive_count() const noexcept { return m_; }
  double watchdog_timeout() const noexcept { return static_cast<double>(watchdog_ns_) * 1e-9; }
  bool has_session() const noexcept { return active_.open; }
  const drive_protocol::Endpoint& session_peer() const noexcept { return active_.peer; }
  bool has_pending_session() const noexcept { return proposed_.open; }

 private:
  Outgoing drop(DropReason reason) noexcept;
  Outgoing on_identity(const std::uint8_t* data, std::size_t size,
                       const drive_protocol::Endpoint& from, std::int64_t now_ns, std::uint8_t* out,
                       std::size_t capacity) noexcept;
  Outgoing on_control(const std::uint8_t* data, std::size_t size,
                      const drive_protocol::Endpoint& from, std::int64_t now_ns, std::uint8_t* out,
                      std::size_t capacity) noexcept;
  Outgoing on_target(const std::uint8_t* data, std::size_t size,
                     const drive_protocol::Endpoint& from, std::int64_t now_ns, std::uint8_t* out,
                     std::size_t capacity) noexcept;
  drive_protocol::ControlResult apply_control(const drive_protocol::ControlMessage& c) noexcept;
  /// Runs one sample for an accepted target frame.
  void run_sample(const drive_protocol::TargetFrame& frame) noexcept;
  void run_due_injections() noexcept;
  void raise_fault(int drive, drive_protocol::FaultCode code, const char* why) noexcept;
  void freeze_encoder(int drive) noexcept;
  void stop_all(drive_protocol::FaultCode reason) noexcept;
  bool any_enabled() const noexcept;
  /// Logs the drives whose state changed since the last call.
  void log_transitions(const char* cause) noexcept;
  /// True with probability percent / 100 (no draw when percent is 0).
  bool roll(std::mt19937_64& rng, double percent) noexcept;

  struct PendingInjection {
    bool active = false;
    TimedInjection::Kind kind = TimedInjection::Kind::kRaiseFault;
    int drive = 0;
    double at = 0.0;
    drive_protocol::FaultCode code = drive_protocol::FaultCode::kInjected;
  };

  PlantSimulator plant_;
  int m_ = 0;
  double Ts_ = 0.0;
  std::int64_t watchdog_ns_ = 0;
  int link_error_limit_ = 0;
  double over_torque_ratio_ = 1.0;
  bool control_messages_ = true;
  std::array<char, drive_protocol::kRobotNameSize> robot_name_{};

  std::array<drive_protocol::DriveStateMachine, drive_protocol::kMaxDrives> drives_{};
  std::array<drive_protocol::DriveState, drive_protocol::kMaxDrives> logged_state_{};
  std::array<double, drive_protocol::kMaxDrives> gear_ratio_{};
  std::array<double, drive_protocol::kMaxDrives> torque_limit_{};
  std::array<bool, drive_protocol::kMaxDrives> limited_{};
  std::array<bool, drive_protocol::kMaxDrives> frozen_{};
  std::array<double, drive_protocol::kMaxDrives> frozen_position_{};
  Eigen::VectorXd torque_, q1_, dq1_;

  // The link.
  struct LinkSession {
    bool open = false;
    drive_protocol::Endpoint peer;
    drive_protocol::MacKey key;  ///< the session key K_s
    drive_protocol::SequenceChecker rx;
  };
  /// The proposed (pending) session becomes the active one (a valid frame of it arrived).
  void confirm_proposed() noexcept;
  drive_protocol::LinkKey psk_{};
  drive_protocol::MacKey hello_key_, control_key_;
  LinkSession active_, proposed_;
  drive_protocol::SequenceChecker control_rx_;
  drive_protocol::SequenceCounter tx_sequence_;
  std::int64_t last_valid_ns_ = 0;
  int consecutive_invalid_ = 0;

  // Fault injection.
  double drop_percent_ = 0.0, drop_reply_percent_ = 0.0, corrupt_percent_ = 0.0;
  std::int64_t delay_ns_ = 0;
  std::mt19937_64 drop_rng_, reply_drop_rng_, corrupt_rng_;
  std::array<PendingInjection, kMaxTimedInjections> pending_{};

  EmulatorStats stats_;
};

}  // namespace pgpc::emulator
