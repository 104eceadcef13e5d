#pragma once
// The bridge's side of the drive link with no I/O: the twin of the emulator's
// DriveEmulator::handle(now). It builds the frames the bridge sends (identity request, target
// frames) and judges every datagram the bridge receives (receive filtering: foreign sender,
// CRC, header, drive count, sequence, the sample answered), keeps the drives' state as the last
// accepted actual frame shows it, decides the CiA 402 bring-up step and checks the identity
// reply against the robot. The caller owns the socket and the clock (ProtocolDrives in
// components/loop does it over UdpSocket; the tests hand frames to the emulator core directly).
//
// Session (README.md, "Session and MAC"): the identity request carries a fresh nonce and is
// sealed with the hello key; the reply's MAC must verify under the session key derived from
// both nonces, which then seals every target frame and must verify on every actual frame.
//
// Ports (units at the joint):
//   out  IdentityRequest, TargetFrame (controlword, torque [N m] per drive, sample k)
//   in   IdentityReply (drive count, gear ratios, torque limits [N m], Ts [s]),
//        ActualFrame (state, fault code, angle [rad], velocity [rad/s] per drive)
//
// Every member but configure() and identity_mismatch() is noexcept and allocates nothing.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "drive_protocol/frames.hpp"
#include "drive_protocol/sequence.hpp"
#include "drive_protocol/session.hpp"
#include "drive_protocol/udp_socket.hpp"

namespace pgpc::drive_protocol {

/// What the bridge expects of the drives: its robot description and the deployment's Ts.
struct ExpectedDrives {
  int drive_count = 0;
  std::array<double, kMaxDrives> gear_ratio{};
  std::array<double, kMaxDrives> torque_limit{};  ///< [N m] at the joint
  double sample_time = 0.0;                       ///< [s]
  double tolerance = 1e-9;  ///< relative, for gear ratios, torque limits and Ts
};

/// "" when the identity reply agrees with `expected`, else what differs (the first thing, with
/// both values; drives 0-based).
std::string identity_mismatch(const IdentityReply& reply, const ExpectedDrives& expected);

/// Every counter of the bridge's side of the link, in one place (the stats file's figures).
struct DriveClientCounters {
  std::uint64_t frames_sent = 0;  ///< datagrams handed to the socket successfully
  std::uint64_t send_errors = 0;
  std::uint64_t datagrams = 0;         ///< every datagram received
  std::uint64_t receive_errors = 0;    ///< the socket failed (not a datagram)
  std::uint64_t actual_accepted = 0;   ///< actual frames answering the awaited target frame
  std::uint64_t identity_replies = 0;  ///< accepted (answering the pending request)
  std::uint64_t dropped_foreign = 0;   ///< from another address than the drives'
  std::uint64_t dropped_crc = 0;
  std::uint64_t dropped_invalid = 0;  ///< header, size, values, drive count, type
  std::uint64_t dropped_duplicate = 0;
  std::uint64_t dropped_out_of_sequence = 0;
  std::uint64_t dropped_late = 0;        ///< answers an older target frame than the awaited one
  std::uint64_t dropped_unexpected = 0;  ///< an identity reply nobody is waiting for
  std::uint64_t dropped_bad_mac = 0;     ///< a MAC that does not verify (forged, other session)
  std::uint64_t nonce_failures = 0;      ///< the system gave no random nonce
  int consecutive_errors = 0;            ///< invalid datagrams from the drives in a row
};

/// What receive() made of a datagram.
enum class Received : std::uint8_t {
  kDropped,   ///< counted in DriveClientCounters, never used
  kIdentity,  ///< the identity reply to the pending request: identity() holds it
  kActual,    ///< the actual frame answering the awaited target frame: drive() holds it
};

class DriveClient {
 public:
  /// The drives' endpoint, their count (the robot's arm count, 1..kMaxDrives) and the link's
  /// pre-shared key.
  void configure(const Endpoint& drives, int drive_count, const LinkKey& key,
                 std::uint32_t first_sequence = 1);

  const Endpoint& drives_endpoint() const noexcept { return drives_; }
  int drive_count() const noexcept { return m_; }

  // --- Frames out (each returns the size written into out, 0 when it does not fit) ---------

  /// An identity request with a fresh nonce, sealed; its reply is awaited from now on (an
  /// older request's is not). 0 also when no nonce could be drawn (counted).
  std::size_t identity_request(std::uint8_t* out, std::size_t capacity) noexcept;
  /// Target frame for sample k: `controlword` on every drive, torque[i] (nullptr: zero),
  /// sealed with the session key. Its answer (sample k) is awaited from now on.
  std::size_t target(std::uint64_t k, std::uint16_t controlword, const double* torque,
                     std::uint8_t* out, std::size_t capacity) noexcept;
  /// The caller's socket's verdicts.
  void count_send(bool ok) noexcept;
  void count_receive_error() noexcept { ++counters_.receive_errors; }

  // --- Frames in ------------------------------------------------------------------------

  Received receive(const std::uint8_t* data, std::size_t size, const Endpoint& from) noexcept;

  const IdentityReply& identity() const noexcept { return identity_; }
  /// True once an identity reply verified: the session key is set.
  bool identified() const noexcept { return identified_; }
  /// The session's key (tests and tools seal frames of their own with it).
  const MacKey& session_key() const noexcept { return session_key_; }
  /// Drive i as the last accepted actual frame showed it.
  const DriveActual& drive(int i) const noexcept {
    return actual_.drives[static_cast<std::size_t>(i)];
  }
  /// The last accepted actual frame (valid after the first kActual).
  const ActualFrame& actual() const noexcept { return actual_; }

  // --- The drives' states (CiA 402 bring-up and supervision) ----------------------------

  bool all_in(DriveState state) const noexcept;
  /// The first drive in fault state, -1 if none.
  int first_in_fault() const noexcept;
  /// The first drive in fault or with a latched fault code (the start-up refusal), -1 if none.
  int first_with_fault() const noexcept;
  /// The first drive not operation-enabled or with a latched code (the run's check), -1 if none.
  int first_not_running() const noexcept;
  /// The next controlword of the bring-up towards operation-enabled: shutdown until every
  /// drive is ready-to-switch-on (or already enabled), then enable operation.
  std::uint16_t bring_up_controlword() const noexcept;

  const DriveClientCounters& counters() const noexcept { return counters_; }
  /// Frames missing in the sequence gaps of the actual frames.
  std::uint64_t sequence_gaps_lost() const noexcept { return rx_sequence_.lost(); }

 private:
  Received drop_invalid(std::uint64_t& counter) noexcept;

  Endpoint drives_;
  int m_ = 0;
  LinkKey psk_{};
  MacKey hello_key_, session_key_;
  Nonce nonce_{};
  SequenceCounter tx_sequence_{1};
  SequenceChecker rx_sequence_;
  bool awaiting_identity_ = false;
  std::uint32_t identity_sequence_ = 0;
  std::uint64_t awaited_sample_ = 0;
  bool awaiting_actual_ = false;
  IdentityReply identity_;
  bool identified_ = false;
  ActualFrame actual_;
  ActualFrame scratch_;
  DriveClientCounters counters_;
};

}  // namespace pgpc::drive_protocol
