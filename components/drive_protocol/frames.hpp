#pragma once
// Frames of the drive link (one frame = one UDP datagram) and their encoding. README.md has the
// byte-offset tables; this header is the same layout in code.
//
// Every frame: a 20-byte header, a body that depends on the type, a 16-byte MAC (session.hpp:
// HMAC-SHA256 truncated, over header and body) and a 4-byte CRC-32 trailer. All integers
// little-endian, all reals IEEE 754 binary64 little-endian, no padding beyond the reserved
// fields listed (sent as 0, ignored on receipt). The CRC covers every byte before it, the MAC
// included: the CRC is for line errors, the MAC for senders without the key.
//
//   header  0 magic u32 = kMagic ("PGPC")   4 version u8   5 type u8   6 drive_count u8
//           7 flags u8 (reserved)           8 sequence u32             12 sample u64
//
// Units: torques [N m] at the JOINT (gear output side), positions [rad] and velocities [rad/s]
// at the joint, times [s].
//
// encode() and decode() are noexcept, allocate nothing and touch only the caller's buffers.
// encode() leaves the MAC zero (an unsealed frame, CRC valid): seal() it with the right key
// before sending; decode() checks the layout and the CRC, verify_mac() the MAC.

#include <array>
#include <cstddef>
#include <cstdint>

#include "drive_protocol/drive_state_machine.hpp"
#include "drive_protocol/fault_codes.hpp"
#include "drive_protocol/session.hpp"

namespace pgpc::drive_protocol {

inline constexpr std::uint32_t kMagic = 0x43504750u;  ///< the bytes 'P' 'G' 'P' 'C' on the wire
inline constexpr std::uint8_t kProtocolVersion = 2;   ///< 2: sessions and a MAC on every frame
inline constexpr int kMaxDrives = 8;                  ///< = pgpc::kMaxArms
inline constexpr std::size_t kRobotNameSize = 32;     ///< NUL-padded, at most 31 characters

enum class FrameType : std::uint8_t {
  kTarget = 1,           ///< bridge -> drives, once per cycle: controlword + torque per drive
  kActual = 2,           ///< drives -> bridge, the answer to one target frame
  kIdentityRequest = 3,  ///< bridge -> drives: opens a session
  kIdentityReply = 4,    ///< drives -> bridge: drive count, gear ratios, torque limits, ...
  kControl = 5,          ///< tool -> emulator: fault injection at run time
  kControlReply = 6,     ///< emulator -> tool
};

const char* to_string(FrameType type) noexcept;

// Sizes [bytes] (README.md's tables).
inline constexpr std::size_t kHeaderSize = 20;
inline constexpr std::size_t kCrcSize = 4;
inline constexpr std::size_t kTargetDriveSize = 12;
inline constexpr std::size_t kActualPrefixSize = 16;
inline constexpr std::size_t kActualDriveSize = 32;
inline constexpr std::size_t kIdentityRequestBodySize = kNonceSize;  ///< the bridge's nonce
inline constexpr std::size_t kIdentityPrefixSize = 72;               ///< with the drives' nonce
inline constexpr std::size_t kIdentityDriveSize = 16;
inline constexpr std::size_t kControlBodySize = 16;

/// Bytes after the body: the MAC and the CRC.
inline constexpr std::size_t kTrailerSize = kMacSize + kCrcSize;

/// Size of a frame of `type` with `drive_count` drives (the count matters for target, actual
/// and identity reply; the others carry none). 0 for an unknown type or a count out of range.
constexpr std::size_t frame_size(FrameType type, int drive_count) noexcept {
  if (drive_count < 0 || drive_count > kMaxDrives) return 0;
  const auto m = static_cast<std::size_t>(drive_count);
  switch (type) {
    case FrameType::kTarget:
      return kHeaderSize + kTargetDriveSize * m + kTrailerSize;
    case FrameType::kActual:
      return kHeaderSize + kActualPrefixSize + kActualDriveSize * m + kTrailerSize;
    case FrameType::kIdentityRequest:
      return kHeaderSize + kIdentityRequestBodySize + kTrailerSize;
    case FrameType::kIdentityReply:
      return kHeaderSize + kIdentityPrefixSize + kIdentityDriveSize * m + kTrailerSize;
    case FrameType::kControl:
    case FrameType::kControlReply:
      return kHeaderSize + kControlBodySize + kTrailerSize;
  }
  return 0;
}

/// Largest frame of the protocol (an actual frame of kMaxDrives drives): a receive buffer of
/// this size holds any valid frame.
inline constexpr std::size_t kMaxFrameSize = frame_size(FrameType::kActual, kMaxDrives);

// --- Frame contents ---

struct DriveTarget {
  std::uint16_t controlword = 0;  ///< see controlword:: (CiA 402 6040h)
  double torque = 0.0;            ///< target torque at the joint [N m]
};

/// Bridge -> drives, one per cycle. sample = the bridge's sample number k: the torques are for
/// [t_k, t_k+1].
struct TargetFrame {
  std::uint32_t sequence = 0;
  std::uint64_t sample = 0;
  int drive_count = 0;
  std::array<DriveTarget, kMaxDrives> drives{};
};

struct DriveActual {
  std::uint16_t statusword = 0;  ///< see statusword:: (CiA 402 6041h)
  DriveState state = DriveState::kNotReadyToSwitchOn;
  FaultCode fault_code = FaultCode::kNone;  ///< latched code (README.md's table)
  double position = 0.0;                    ///< encoder angle at the joint [rad]
  double velocity = 0.0;                    ///< at the joint [rad/s]
  double torque = 0.0;  ///< torque applied over the last sample, at the joint [N m]
};

/// Drives -> bridge, the answer to one target frame: the encoders after the sample it drove.
struct ActualFrame {
  std::uint32_t sequence = 0;           ///< the drives' own counter
  std::uint64_t sample = 0;             ///< the sample of the target frame answered (echo)
  std::uint32_t answered_sequence = 0;  ///< the sequence of the target frame answered
  std::uint32_t rx_errors = 0;          ///< frames the drives dropped so far (any reason)
  std::uint64_t drive_sample = 0;       ///< samples the drives have run; measured at this*Ts
  int drive_count = 0;
  std::array<DriveActual, kMaxDrives> drives{};
};

/// Bridge -> drives: proposes a session (sealed with the hello key). Carries no drives.
struct IdentityRequest {
  std::uint32_t sequence = 0;
  Nonce nonce{};  ///< the bridge's, fresh per request
};

struct DriveIdentity {
  double gear_ratio = 1.0;    ///< motor angle / joint angle [-]
  double torque_limit = 0.0;  ///< |torque| bound at the joint [N m]
};

/// Drives -> bridge, the answer to an identity request (sequence echoes the request's).
struct IdentityReply {
  std::uint32_t sequence = 0;
  std::uint64_t sample = 0;  ///< samples the drives have run so far
  std::uint16_t version_major = 0, version_minor = 0, version_patch = 0;  ///< of the emulator
  double sample_time = 0.0;                       ///< Ts the drives integrate per target frame [s]
  double watchdog_timeout = 0.0;                  ///< the drives' watchdog [s]
  std::array<char, kRobotNameSize> robot_name{};  ///< NUL-terminated
  Nonce nonce{};  ///< the drives', fresh per request; with the request's it makes the session key
  int drive_count = 0;
  std::array<DriveIdentity, kMaxDrives> drives{};
};

/// Copies at most kRobotNameSize - 1 characters of `name` into reply.robot_name.
void set_robot_name(IdentityReply& reply, const char* name) noexcept;

enum class ControlOp : std::uint16_t {
  kSetDropPercent = 1,       ///< value: % of target frames lost before the drives see them
  kSetDropReplyPercent = 2,  ///< value: % of actual frames lost after the drives ran
  kSetDelay = 3,             ///< value: delay of every actual frame [ms]
  kSetCorruptPercent = 4,    ///< value: % of actual frames sent with a wrong CRC
  kFreezeEncoder = 5,        ///< drive: its encoder holds its last reading (velocity 0)
  kReleaseEncoder = 6,       ///< drive: its encoder reads again
  kRaiseFault = 7,           ///< drive, fault_code (0: injected), value: drive time [s]
                             ///< (at or before now: at once)
  kClearInjections = 8,      ///< every injection off, encoders released, pending faults dropped
};

enum class ControlResult : std::uint16_t {
  kOk = 0,
  kUnknownOp = 1,
  kBadDrive = 2,
  kBadValue = 3,
  kRefused = 4,  ///< control messages are switched off in the emulator's config
  kFull = 5,     ///< too many pending timed faults
};

const char* to_string(ControlOp op) noexcept;
const char* to_string(ControlResult result) noexcept;

/// Control message and its reply have one layout; a request carries result kOk (0), the reply
/// echoes the request's sequence, op, drive, code and value with the result.
struct ControlMessage {
  std::uint32_t sequence = 0;
  ControlOp op = ControlOp::kClearInjections;
  std::uint16_t drive = 0;
  std::uint16_t fault_code = 0;
  ControlResult result = ControlResult::kOk;
  double value = 0.0;
};

// --- Encoding ---

enum class DecodeStatus : std::uint8_t {
  kOk,
  kTooShort,  ///< fewer bytes than header + MAC + CRC
  kBadCrc,    ///< the trailer is not the CRC-32 of the bytes before it
  kBadMagic,
  kBadVersion,
  kBadType,        ///< unknown type, or not the type asked for
  kBadDriveCount,  ///< above kMaxDrives, or not 0 where the type carries no drives
  kBadSize,        ///< length differs from frame_size(type, drive_count)
  kNonFinite,      ///< a real field is NaN or infinite
  kBadValue,       ///< an enumerated field (drive state) out of range
};

const char* to_string(DecodeStatus status) noexcept;

struct FrameHeader {
  FrameType type = FrameType::kTarget;
  int drive_count = 0;
  std::uint32_t sequence = 0;
  std::uint64_t sample = 0;
};

/// Validates a datagram in this order: length >= header + CRC, CRC, magic, version, type, drive
/// count, exact length; fills `header` on kOk. Any single flipped bit gives kBadCrc.
DecodeStatus decode_header(const std::uint8_t* data, std::size_t size,
                           FrameHeader& header) noexcept;

/// Each writes the frame into out[0, size) and returns its size; 0 (nothing usable written)
/// when capacity is too small or drive_count is out of [0, kMaxDrives].
std::size_t encode(const TargetFrame& frame, std::uint8_t* out, std::size_t capacity) noexcept;
std::size_t encode(const ActualFrame& frame, std::uint8_t* out, std::size_t capacity) noexcept;
std::size_t encode(const IdentityRequest& frame, std::uint8_t* out, std::size_t capacity) noexcept;
std::size_t encode(const IdentityReply& frame, std::uint8_t* out, std::size_t capacity) noexcept;
/// type: kControl for a request, kControlReply for a reply.
std::size_t encode(const ControlMessage& frame, FrameType type, std::uint8_t* out,
                   std::size_t capacity) noexcept;

/// Each runs decode_header(), requires the matching type, then checks the fields (finite reals,
/// drive state in range); `frame` is filled on kOk only.
DecodeStatus decode(const std::uint8_t* data, std::size_t size, TargetFrame& frame) noexcept;
DecodeStatus decode(const std::uint8_t* data, std::size_t size, ActualFrame& frame) noexcept;
DecodeStatus decode(const std::uint8_t* data, std::size_t size, IdentityRequest& frame) noexcept;
DecodeStatus decode(const std::uint8_t* data, std::size_t size, IdentityReply& frame) noexcept;
/// Accepts kControl and kControlReply; `type` tells which it was.
DecodeStatus decode(const std::uint8_t* data, std::size_t size, ControlMessage& frame,
                    FrameType& type) noexcept;

}  // namespace pgpc::drive_protocol
