#pragma once
// The per-drive state machine, after CiA 402 (the device profile of servo drives) but reduced to
// the states a torque-controlled drive on this link needs; README.md has the diagram.
//
//   not-ready-to-switch-on --power_up()--> switch-on-disabled
//   switch-on-disabled  --shutdown--> ready-to-switch-on
//   ready-to-switch-on  --enable operation--> operation-enabled      (refused while a fault
//                                                                     code is latched)
//   ready-to-switch-on  --disable voltage | quick stop--> switch-on-disabled
//   operation-enabled   --shutdown | disable operation--> ready-to-switch-on
//   operation-enabled   --disable voltage--> switch-on-disabled
//   operation-enabled   --quick stop--> quick-stop-active
//   quick-stop-active   --disable voltage--> switch-on-disabled
//   quick-stop-active   --enable operation--> operation-enabled      (refused while latched)
//   any state           --fault()--> fault
//   fault               --fault reset (rising edge of bit 7)--> switch-on-disabled
//
// There is no separate switched-on state: "switch on" (x0111) from ready-to-switch-on changes
// nothing and from operation-enabled disables operation. Torque is applied in operation-enabled
// only; every other state applies zero torque (quick stop included: see README.md).
//
// A fault code is latched by fault() (the state is then fault) and by stop() (watchdog, session
// restart: the drive quick-stops but is not in fault). A rising edge of the fault-reset bit
// clears the latched code in any state; holding the bit high does nothing more, and a second
// reset needs the bit to drop first. While the bit is high no other command is decoded.

#include <cstdint>

#include "drive_protocol/fault_codes.hpp"

namespace pgpc::drive_protocol {

enum class DriveState : std::uint8_t {
  kNotReadyToSwitchOn = 0,
  kSwitchOnDisabled = 1,
  kReadyToSwitchOn = 2,
  kOperationEnabled = 3,
  kQuickStopActive = 4,
  kFault = 5,
};
inline constexpr std::uint8_t kDriveStateCount = 6;

const char* to_string(DriveState state) noexcept;

/// Controlword bits (CiA 402 object 6040h).
namespace controlword {
inline constexpr std::uint16_t kSwitchOnBit = 1u << 0;
inline constexpr std::uint16_t kEnableVoltageBit = 1u << 1;
inline constexpr std::uint16_t kQuickStopBit = 1u << 2;  ///< active LOW: 0 requests a quick stop
inline constexpr std::uint16_t kEnableOperationBit = 1u << 3;
inline constexpr std::uint16_t kFaultResetBit = 1u << 7;  ///< acts on its rising edge only
// The commands, as a master writes them.
inline constexpr std::uint16_t kShutdown = 0x0006;         ///< 0xxx x110
inline constexpr std::uint16_t kSwitchOn = 0x0007;         ///< 0xxx 0111 (disable operation)
inline constexpr std::uint16_t kEnableOperation = 0x000F;  ///< 0xxx 1111 (switch on + enable)
inline constexpr std::uint16_t kQuickStop = 0x0002;        ///< 0xxx x01x
inline constexpr std::uint16_t kDisableVoltage = 0x0000;   ///< 0xxx xx0x
inline constexpr std::uint16_t kFaultReset = 0x0080;       ///< 0 -> 1 on bit 7
}  // namespace controlword

/// Statusword bits (CiA 402 object 6041h).
namespace statusword {
inline constexpr std::uint16_t kReadyToSwitchOnBit = 1u << 0;
inline constexpr std::uint16_t kSwitchedOnBit = 1u << 1;
inline constexpr std::uint16_t kOperationEnabledBit = 1u << 2;
inline constexpr std::uint16_t kFaultBit = 1u << 3;
inline constexpr std::uint16_t kVoltageEnabledBit = 1u << 4;
inline constexpr std::uint16_t kQuickStopBit = 1u << 5;  ///< active LOW: 0 while quick-stopping
inline constexpr std::uint16_t kSwitchOnDisabledBit = 1u << 6;
inline constexpr std::uint16_t kWarningBit = 1u << 7;  ///< a fault code is latched (not in fault)
inline constexpr std::uint16_t kRemoteBit = 1u << 9;   ///< the controlword of the link is obeyed
inline constexpr std::uint16_t kInternalLimitBit = 1u << 11;  ///< torque clamped this cycle
/// The bits that identify the state (CiA 402's mask 0x006F).
inline constexpr std::uint16_t kStateMask = 0x006F;
}  // namespace statusword

/// What a controlword asks for (fault reset edge aside).
enum class DriveCommand : std::uint8_t {
  kDisableVoltage,
  kQuickStop,
  kShutdown,
  kSwitchOn,  ///< switch on without enable operation (= disable operation)
  kEnableOperation,
  kFaultReset,  ///< bit 7 set: nothing else is decoded
};

DriveCommand decode_controlword(std::uint16_t controlword) noexcept;
const char* to_string(DriveCommand command) noexcept;

/// The state of the statusword's state bits (kStateMask); kNotReadyToSwitchOn when they spell
/// no state of this machine.
DriveState state_from_statusword(std::uint16_t statusword) noexcept;

class DriveStateMachine {
 public:
  /// Power-up self-test done: not-ready-to-switch-on -> switch-on-disabled (else no change).
  void power_up() noexcept;

  /// One controlword, as received in one target frame. Returns the new state.
  DriveState apply(std::uint16_t controlword) noexcept;

  /// A fault: any state -> fault, zero torque. The first code is kept while in fault.
  void fault(FaultCode code) noexcept;

  /// Stop without a fault (watchdog, session restart): operation-enabled -> quick-stop-active;
  /// latches `reason` in every state but fault (the first latched code is kept), which blocks
  /// enable operation until a fault reset.
  void stop(FaultCode reason) noexcept;

  DriveState state() const noexcept { return state_; }
  FaultCode fault_code() const noexcept { return fault_code_; }
  bool torque_enabled() const noexcept { return state_ == DriveState::kOperationEnabled; }
  /// The statusword of the current state; `internal_limit`: the torque was clamped this cycle.
  std::uint16_t statusword(bool internal_limit = false) const noexcept;

 private:
  DriveState state_ = DriveState::kNotReadyToSwitchOn;
  FaultCode fault_code_ = FaultCode::kNone;
  std::uint16_t last_controlword_ = 0;
};

}  // namespace pgpc::drive_protocol
