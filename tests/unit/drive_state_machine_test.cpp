// The per-drive CiA 402 state machine (components/drive_protocol).

#include "drive_link_support.hpp"

namespace pgpc {
namespace {

namespace dp = drive_protocol;
namespace cw = dp::controlword;
namespace sw = dp::statusword;
using dp::DecodeStatus;
using dp::DriveState;
using dp::FaultCode;
using dp::FrameType;
using test::source_path;
using namespace pgpc::test_link;

// --- State machine ---

dp::DriveStateMachine enabled_drive() {
  dp::DriveStateMachine d;
  d.power_up();
  d.apply(cw::kShutdown);
  d.apply(cw::kEnableOperation);
  return d;
}

TEST(DriveStateMachine, PowerUpLeadsToSwitchOnDisabledAndCommandsBeforeItDoNothing) {
  dp::DriveStateMachine d;
  EXPECT_EQ(d.state(), DriveState::kNotReadyToSwitchOn);
  EXPECT_EQ(d.apply(cw::kShutdown), DriveState::kNotReadyToSwitchOn);
  EXPECT_EQ(d.statusword(), 0);
  d.power_up();
  EXPECT_EQ(d.state(), DriveState::kSwitchOnDisabled);
}

TEST(DriveStateMachine, ShutdownThenEnableOperationEnablesTheDrive) {
  dp::DriveStateMachine d;
  d.power_up();
  EXPECT_EQ(d.apply(cw::kEnableOperation), DriveState::kSwitchOnDisabled);  // needs shutdown first
  EXPECT_EQ(d.apply(cw::kShutdown), DriveState::kReadyToSwitchOn);
  EXPECT_EQ(d.apply(cw::kSwitchOn), DriveState::kReadyToSwitchOn);  // no switched-on state
  EXPECT_FALSE(d.torque_enabled());
  EXPECT_EQ(d.apply(cw::kEnableOperation), DriveState::kOperationEnabled);
  EXPECT_TRUE(d.torque_enabled());
  EXPECT_EQ(d.apply(cw::kEnableOperation), DriveState::kOperationEnabled);  // level: stays
  EXPECT_EQ(d.apply(cw::kSwitchOn), DriveState::kReadyToSwitchOn);          // disable operation
  EXPECT_EQ(d.apply(cw::kEnableOperation), DriveState::kOperationEnabled);
  EXPECT_EQ(d.apply(cw::kShutdown), DriveState::kReadyToSwitchOn);
  EXPECT_EQ(d.apply(cw::kDisableVoltage), DriveState::kSwitchOnDisabled);
  d = enabled_drive();
  EXPECT_EQ(d.apply(cw::kDisableVoltage), DriveState::kSwitchOnDisabled);
}

TEST(DriveStateMachine, StatuswordsFollowTheCia402Patterns) {
  dp::DriveStateMachine d;
  d.power_up();
  EXPECT_EQ(d.statusword() & sw::kStateMask, 0x0040);
  d.apply(cw::kShutdown);
  EXPECT_EQ(d.statusword() & sw::kStateMask, 0x0021);
  d.apply(cw::kEnableOperation);
  EXPECT_EQ(d.statusword() & sw::kStateMask, 0x0027);
  EXPECT_NE(d.statusword() & sw::kVoltageEnabledBit, 0);
  EXPECT_NE(d.statusword() & sw::kRemoteBit, 0);
  EXPECT_EQ(d.statusword(false) & sw::kInternalLimitBit, 0);
  EXPECT_NE(d.statusword(true) & sw::kInternalLimitBit, 0);
  d.apply(cw::kQuickStop);
  EXPECT_EQ(d.statusword() & sw::kStateMask, 0x0007);  // quick-stop bit low
  d.fault(FaultCode::kInjected);
  EXPECT_EQ(d.statusword() & 0x004F, 0x0008);
  EXPECT_EQ(d.statusword() & sw::kWarningBit, 0);  // a fault is not a warning
  // The statusword names the state back.
  for (const DriveState s :
       {DriveState::kSwitchOnDisabled, DriveState::kReadyToSwitchOn, DriveState::kOperationEnabled,
        DriveState::kQuickStopActive, DriveState::kFault}) {
    dp::DriveStateMachine m;
    m.power_up();
    if (s != DriveState::kSwitchOnDisabled) m.apply(cw::kShutdown);
    if (s == DriveState::kOperationEnabled || s == DriveState::kQuickStopActive) {
      m.apply(cw::kEnableOperation);
    }
    if (s == DriveState::kQuickStopActive) m.apply(cw::kQuickStop);
    if (s == DriveState::kFault) m.fault(FaultCode::kInjected);
    ASSERT_EQ(m.state(), s);
    EXPECT_EQ(dp::state_from_statusword(m.statusword(true)), s) << dp::to_string(s);
  }
}

TEST(DriveStateMachine, ControlwordsDecodeAsTheCia402CommandTable) {
  EXPECT_EQ(dp::decode_controlword(0x0006), dp::DriveCommand::kShutdown);
  EXPECT_EQ(dp::decode_controlword(0x000E), dp::DriveCommand::kShutdown);
  EXPECT_EQ(dp::decode_controlword(0x0007), dp::DriveCommand::kSwitchOn);
  EXPECT_EQ(dp::decode_controlword(0x000F), dp::DriveCommand::kEnableOperation);
  EXPECT_EQ(dp::decode_controlword(0x0002), dp::DriveCommand::kQuickStop);
  EXPECT_EQ(dp::decode_controlword(0x000B), dp::DriveCommand::kQuickStop);
  EXPECT_EQ(dp::decode_controlword(0x0000), dp::DriveCommand::kDisableVoltage);
  EXPECT_EQ(dp::decode_controlword(0x000D), dp::DriveCommand::kDisableVoltage);
  EXPECT_EQ(dp::decode_controlword(0x0080), dp::DriveCommand::kFaultReset);
  EXPECT_EQ(dp::decode_controlword(0x008F), dp::DriveCommand::kFaultReset);
}

TEST(DriveStateMachine, QuickStopHoldsUntilDisabledOrReenabled) {
  dp::DriveStateMachine d = enabled_drive();
  EXPECT_EQ(d.apply(cw::kQuickStop), DriveState::kQuickStopActive);
  EXPECT_FALSE(d.torque_enabled());
  EXPECT_EQ(d.apply(cw::kQuickStop), DriveState::kQuickStopActive);
  EXPECT_EQ(d.apply(cw::kShutdown), DriveState::kQuickStopActive);
  EXPECT_EQ(d.apply(cw::kSwitchOn), DriveState::kQuickStopActive);
  EXPECT_EQ(d.apply(cw::kEnableOperation), DriveState::kOperationEnabled);  // re-enabled
  EXPECT_EQ(d.apply(cw::kQuickStop), DriveState::kQuickStopActive);
  EXPECT_EQ(d.apply(cw::kDisableVoltage), DriveState::kSwitchOnDisabled);  // disabled
  EXPECT_EQ(d.fault_code(), FaultCode::kNone);
}

TEST(DriveStateMachine, WatchdogStopLatchesACodeThatBlocksEnablingUntilAFaultReset) {
  dp::DriveStateMachine d = enabled_drive();
  d.stop(FaultCode::kWatchdogTimeout);
  EXPECT_EQ(d.state(), DriveState::kQuickStopActive);
  EXPECT_EQ(d.fault_code(), FaultCode::kWatchdogTimeout);
  EXPECT_NE(d.statusword() & sw::kWarningBit, 0);
  // The bridge still holds "enable operation": the drive must not resume on its own.
  EXPECT_EQ(d.apply(cw::kEnableOperation), DriveState::kQuickStopActive);
  d.stop(FaultCode::kSessionRestart);  // the first reason is kept
  EXPECT_EQ(d.fault_code(), FaultCode::kWatchdogTimeout);
  EXPECT_EQ(d.apply(cw::kFaultReset), DriveState::kQuickStopActive);  // acknowledged
  EXPECT_EQ(d.fault_code(), FaultCode::kNone);
  EXPECT_EQ(d.statusword() & sw::kWarningBit, 0);
  EXPECT_EQ(d.apply(cw::kEnableOperation), DriveState::kOperationEnabled);

  // Latched while disabled, the code blocks the way through ready-to-switch-on as well.
  dp::DriveStateMachine e;
  e.power_up();
  e.stop(FaultCode::kWatchdogTimeout);
  EXPECT_EQ(e.state(), DriveState::kSwitchOnDisabled);
  e.apply(cw::kShutdown);
  EXPECT_EQ(e.apply(cw::kEnableOperation), DriveState::kReadyToSwitchOn);
}

TEST(DriveStateMachine, FaultResetActsOnTheRisingEdgeOnly) {
  dp::DriveStateMachine d = enabled_drive();
  d.fault(FaultCode::kInjected);
  EXPECT_EQ(d.state(), DriveState::kFault);
  EXPECT_FALSE(d.torque_enabled());
  EXPECT_EQ(d.apply(cw::kEnableOperation), DriveState::kFault);  // only a reset leaves fault
  EXPECT_EQ(d.apply(cw::kShutdown), DriveState::kFault);
  EXPECT_EQ(d.apply(cw::kFaultReset), DriveState::kSwitchOnDisabled);  // rising edge
  EXPECT_EQ(d.fault_code(), FaultCode::kNone);

  // A new fault while the bit is still high: holding it does nothing more.
  d.fault(FaultCode::kEncoder);
  EXPECT_EQ(d.apply(cw::kFaultReset), DriveState::kFault);
  EXPECT_EQ(d.apply(cw::kFaultReset | cw::kEnableOperation), DriveState::kFault);
  EXPECT_EQ(d.fault_code(), FaultCode::kEncoder);
  // The bit must drop first; then the next rising edge resets.
  EXPECT_EQ(d.apply(cw::kDisableVoltage), DriveState::kFault);
  EXPECT_EQ(d.apply(cw::kFaultReset), DriveState::kSwitchOnDisabled);
  // While the bit is high no other command is decoded.
  EXPECT_EQ(d.apply(cw::kFaultReset | cw::kShutdown), DriveState::kSwitchOnDisabled);
  EXPECT_EQ(d.apply(cw::kShutdown), DriveState::kReadyToSwitchOn);
}

TEST(DriveStateMachine, FaultKeepsItsFirstCodeAndComesFromAnyState) {
  dp::DriveStateMachine d;
  d.fault(FaultCode::kInternal);  // even before power-up
  EXPECT_EQ(d.state(), DriveState::kFault);
  d.fault(FaultCode::kInjected);
  EXPECT_EQ(d.fault_code(), FaultCode::kInternal);
  d.stop(FaultCode::kWatchdogTimeout);  // a stop does not touch a fault
  EXPECT_EQ(d.fault_code(), FaultCode::kInternal);
  EXPECT_EQ(d.state(), DriveState::kFault);
}

}  // namespace
}  // namespace pgpc
