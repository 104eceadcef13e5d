#pragma once
// Fault codes a drive reports in its actual record (16 bit, little-endian on the wire). The
// values follow the CiA 301/402 emergency-code ranges where one fits (so that a reader who knows
// those tables recognises them); the meanings are this project's, listed in README.md.

#include <cstdint>

namespace pgpc::drive_protocol {

enum class FaultCode : std::uint16_t {
  kNone = 0x0000,
  /// |target torque| above over_torque_ratio x torque limit while operation-enabled.
  kOverTorqueRequest = 0x2310,
  /// Internal error of the drive (the emulator: its plant model produced a non-finite state).
  kInternal = 0x6100,
  /// Encoder signal lost or implausible (raised by fault injection; a real drive's own check).
  kEncoder = 0x7305,
  /// Too many consecutive invalid frames (CRC, header) from the link while enabled.
  kLinkErrors = 0x8100,
  /// No valid target frame within the drive's watchdog timeout while operation-enabled.
  kWatchdogTimeout = 0x8130,
  /// Position following error (reserved for a bridge's own supervision and for injection).
  kFollowingError = 0x8611,
  /// Fault raised on purpose by fault injection (config or control message).
  kInjected = 0xFF00,
  /// A new session (identity request) began while drives were operation-enabled.
  kSessionRestart = 0xFF01,
};

/// "none", "over_torque_request", ... (the names the emulator's config accepts); "unknown"
/// for a value outside the list.
const char* to_string(FaultCode code) noexcept;

/// True for the codes listed above.
bool is_known_fault_code(std::uint16_t value) noexcept;

}  // namespace pgpc::drive_protocol
