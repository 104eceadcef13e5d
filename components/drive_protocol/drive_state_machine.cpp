#include "drive_protocol/drive_state_machine.hpp"

namespace pgpc::drive_protocol {

namespace cw = controlword;
namespace sw = statusword;

const char* to_string(DriveState state) noexcept {
  switch (state) {
    case DriveState::kNotReadyToSwitchOn:
      return "not_ready_to_switch_on";
    case DriveState::kSwitchOnDisabled:
      return "switch_on_disabled";
    case DriveState::kReadyToSwitchOn:
      return "ready_to_switch_on";
    case DriveState::kOperationEnabled:
      return "operation_enabled";
    case DriveState::kQuickStopActive:
      return "quick_stop_active";
    case DriveState::kFault:
      return "fault";
  }
  return "unknown";
}

const char* to_string(DriveCommand command) noexcept {
  switch (command) {
    case DriveCommand::kDisableVoltage:
      return "disable_voltage";
    case DriveCommand::kQuickStop:
      return "quick_stop";
    case DriveCommand::kShutdown:
      return "shutdown";
    case DriveCommand::kSwitchOn:
      return "switch_on";
    case DriveCommand::kEnableOperation:
      return "enable_operation";
    case DriveCommand::kFaultReset:
      return "fault_reset";
  }
  return "unknown";
}

DriveCommand decode_controlword(std::uint16_t word) noexcept {
  // CiA 402 table of device control commands, in order of precedence.
  if ((word & cw::kFaultResetBit) != 0) return DriveCommand::kFaultReset;
  if ((word & cw::kEnableVoltageBit) == 0) return DriveCommand::kDisableVoltage;  // xxxx xx0x
  if ((word & cw::kQuickStopBit) == 0) return DriveCommand::kQuickStop;           // xxxx x01x
  if ((word & cw::kSwitchOnBit) == 0) return DriveCommand::kShutdown;             // xxxx x110
  if ((word & cw::kEnableOperationBit) == 0) return DriveCommand::kSwitchOn;      // xxxx 0111
  return DriveCommand::kEnableOperation;                                          // xxxx 1111
}

DriveState state_from_statusword(std::uint16_t word) noexcept {
  // CiA 402 state patterns: x0xx 0000, x1xx 0000, x01x 0001, x01x 0111, x00x 0111, x0xx 1000.
  if ((word & 0x004F) == 0x0000) return DriveState::kNotReadyToSwitchOn;
  if ((word & 0x004F) == 0x0040) return DriveState::kSwitchOnDisabled;
  if ((word & 0x006F) == 0x0021) return DriveState::kReadyToSwitchOn;
  if ((word & 0x006F) == 0x0027) return DriveState::kOperationEnabled;
  if ((word & 0x006F) == 0x0007) return DriveState::kQuickStopActive;
  if ((word & 0x004F) == 0x0008) return DriveState::kFault;
  return DriveState::kNotReadyToSwitchOn;
}

void DriveStateMachine::power_up() noexcept {
  if (state_ == DriveState::kNotReadyToSwitchOn) state_ = DriveState::kSwitchOnDisabled;
}

DriveState DriveStateMachine::apply(std::uint16_t word) noexcept {
  const bool reset_edge =
      (word & cw::kFaultResetBit) != 0 && (last_controlword_ & cw::kFaultResetBit) == 0;
  last_controlword_ = word;
  if (state_ == DriveState::kNotReadyToSwitchOn) return state_;  // self-test not done

  const DriveCommand command = decode_controlword(word);
  if (command == DriveCommand::kFaultReset) {
    if (reset_edge) {
      fault_code_ = FaultCode::kNone;
      if (state_ == DriveState::kFault) state_ = DriveState::kSwitchOnDisabled;
    }
    return state_;
  }
  const bool may_enable = fault_code_ == FaultCode::kNone;
  switch (state_) {
    case DriveState::kSwitchOnDisabled:
      if (command == DriveCommand::kShutdown) state_ = DriveState::kReadyToSwitchOn;
      break;
    case DriveState::kReadyToSwitchOn:
      if (command == DriveCommand::kEnableOperation && may_enable) {
        state_ = DriveState::kOperationEnabled;
      } else if (command == DriveCommand::kDisableVoltage || command == DriveCommand::kQuickStop) {
        state_ = DriveState::kSwitchOnDisabled;
      }
      break;
    case DriveState::kOperationEnabled:
      if (command == DriveCommand::kShutdown || command == DriveCommand::kSwitchOn) {
        state_ = DriveState::kReadyToSwitchOn;
      } else if (command == DriveCommand::kDisableVoltage) {
        state_ = DriveState::kSwitchOnDisabled;
      } else if (command == DriveCommand::kQuickStop) {
        state_ = DriveState::kQuickStopActive;
      }
      break;
    case DriveState::kQuickStopActive:
      if (command == DriveCommand::kDisableVoltage) {
        state_ = DriveState::kSwitchOnDisabled;
      } else if (command == DriveCommand::kEnableOperation && may_enable) {
        state_ = DriveState::kOperationEnabled;
      }
      break;
    case DriveState::kNotReadyToSwitchOn:
    case DriveState::kFault:
      break;  // only a fault reset leaves fault
  }
  return state_;
}

void DriveStateMachine::fault(FaultCode code) noexcept {
  if (state_ != DriveState::kFault || fault_code_ == FaultCode::kNone) fault_code_ = code;
  state_ = DriveState::kFault;
}

void DriveStateMachine::stop(FaultCode reason) noexcept {
  if (state_ == DriveState::kFault) return;
  if (fault_code_ == FaultCode::kNone) fault_code_ = reason;
  if (state_ == DriveState::kOperationEnabled) state_ = DriveState::kQuickStopActive;
}

std::uint16_t DriveStateMachine::statusword(bool internal_limit) const noexcept {
  std::uint16_t word = 0;
  switch (state_) {
    case DriveState::kNotReadyToSwitchOn:
      return 0;
    case DriveState::kSwitchOnDisabled:
      word = sw::kSwitchOnDisabledBit;
      break;
    case DriveState::kReadyToSwitchOn:
      word = sw::kReadyToSwitchOnBit | sw::kVoltageEnabledBit | sw::kQuickStopBit;
      break;
    case DriveState::kOperationEnabled:
      word = sw::kReadyToSwitchOnBit | sw::kSwitchedOnBit | sw::kOperationEnabledBit |
             sw::kVoltageEnabledBit | sw::kQuickStopBit;
      break;
    case DriveState::kQuickStopActive:
      word = sw::kReadyToSwitchOnBit | sw::kSwitchedOnBit | sw::kOperationEnabledBit |
             sw::kVoltageEnabledBit;
      break;
    case DriveState::kFault:
      word = sw::kFaultBit;
      break;
  }
  word |= sw::kRemoteBit;
  if (state_ != DriveState::kFault && fault_code_ != FaultCode::kNone) word |= sw::kWarningBit;
  if (internal_limit) word |= sw::kInternalLimitBit;
  return word;
}

}  // namespace pgpc::drive_protocol
