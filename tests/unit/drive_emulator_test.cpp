// The drive emulator's core (components/drive_emulator) fed frame by frame on the test's own
// clock by TestBridge (the drive client, no socket), and its config.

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

TEST_F(DriveEmulatorCore, IdentityReplyDescribesTheRobotsDrives) {
  emulator::DriveEmulator e;
  e.configure(setup_);
  TestBridge bridge(e);
  dp::IdentityReply id;
  ASSERT_TRUE(bridge.identify(id));
  const RobotDescription& robot = setup_.model->description();
  ASSERT_EQ(id.drive_count, robot.arm_count());
  for (std::size_t i = 0; i < robot.arms.size(); ++i) {
    EXPECT_EQ(id.drives[i].gear_ratio, robot.arms[i].gear_ratio);
    EXPECT_EQ(id.drives[i].torque_limit, robot.arms[i].torque_limit);
  }
  EXPECT_EQ(std::string(id.robot_name.data()), robot.name);
  EXPECT_EQ(id.sample_time, setup_.deploy.Ts);
  EXPECT_EQ(id.watchdog_timeout, 0.05);
  EXPECT_EQ(id.version_minor, emulator::kVersionMinor);
  // Proposed, not yet active: the first target frame with a valid MAC confirms it.
  EXPECT_FALSE(e.has_session());
  EXPECT_TRUE(e.has_pending_session());
  ASSERT_TRUE(bridge.cycle(cw::kShutdown, 0.0));
  EXPECT_TRUE(e.has_session());
  EXPECT_FALSE(e.has_pending_session());
}

TEST_F(DriveEmulatorCore, TargetFramesBeforeTheHandshakeOrFromAnotherPeerAreDropped) {
  emulator::DriveEmulator e;
  e.configure(setup_);
  TestBridge bridge(e);
  EXPECT_FALSE(bridge.cycle(cw::kShutdown, 0.0));
  EXPECT_EQ(e.stats().count(emulator::DropReason::kNoSession), 1u);
  dp::IdentityReply id;
  ASSERT_TRUE(bridge.identify(id));
  TestBridge intruder(e, dp::Endpoint{0x7F000001u, 47097});
  EXPECT_FALSE(intruder.cycle(cw::kShutdown, 0.0));
  EXPECT_EQ(e.stats().count(emulator::DropReason::kForeignPeer), 1u);
  EXPECT_EQ(e.plant().sample(), 0u);
  EXPECT_EQ(e.drive(0).state(), DriveState::kSwitchOnDisabled);
}

TEST_F(DriveEmulatorCore, EnabledDrivesApplyTheirTorqueAndOthersApplyNone) {
  emulator::DriveEmulator e;
  e.configure(setup_);
  TestBridge bridge(e);
  dp::IdentityReply id;
  ASSERT_TRUE(bridge.identify(id));
  dp::ActualFrame a;
  // Drives not enabled: every frame runs a sample, at zero torque.
  ASSERT_TRUE(bridge.cycle(cw::kDisableVoltage, 0.5, &a));
  EXPECT_EQ(a.drive_sample, 1u);
  EXPECT_EQ(a.drives[0].torque, 0.0);
  EXPECT_EQ(a.drives[0].state, DriveState::kSwitchOnDisabled);
  bridge.enable_all();
  const double start = a.drives[0].position;
  const std::vector<double> torques = {0.5, -0.2, 0.0, 0.1};
  for (int k = 0; k < 20; ++k) ASSERT_TRUE(bridge.cycle(cw::kEnableOperation, 0.0, &a, torques));
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(a.drives[i].torque, torques[i]);
  EXPECT_GT(a.drives[0].position - start, 1e-4);  // the robot moved (drive time 0.2 s)
  EXPECT_GT(a.drives[0].velocity, 0.0);
  EXPECT_EQ(a.drive_sample, 23u);
  EXPECT_EQ(e.plant().sample(), 23u);
  EXPECT_EQ(a.drives[0].statusword & sw::kStateMask, 0x0027);
  EXPECT_EQ(a.rx_errors, 0u);
}

TEST_F(DriveEmulatorCore, DuplicateAndOlderFramesAreDroppedAndNeverApplied) {
  emulator::DriveEmulator e;
  e.configure(setup_);
  TestBridge bridge(e);
  dp::IdentityReply id;
  ASSERT_TRUE(bridge.identify(id));
  bridge.enable_all();
  ASSERT_TRUE(bridge.cycle(cw::kEnableOperation, 0.3));
  const std::uint64_t samples = e.plant().sample();
  EXPECT_EQ(bridge.resend().size, 0u);  // the same frame again
  EXPECT_EQ(e.plant().sample(), samples);
  EXPECT_EQ(e.stats().count(emulator::DropReason::kDuplicate), 1u);

  // An older frame (sequence one before the last accepted), with a valid CRC.
  Buffer& f = bridge.frame_bytes();
  const std::size_t n = bridge.last_size();
  f[8] = static_cast<std::uint8_t>(f[8] - 1);
  bridge.seal(f.data(), n);
  EXPECT_EQ(bridge.raw(f.data(), n).size, 0u);
  EXPECT_EQ(e.plant().sample(), samples);
  EXPECT_EQ(e.stats().count(emulator::DropReason::kOutOfSequence), 1u);

  // The drops show in the next answer's rx_errors.
  dp::ActualFrame a;
  ASSERT_TRUE(bridge.cycle(cw::kEnableOperation, 0.3, &a));
  EXPECT_EQ(a.rx_errors, 2u);
}

TEST_F(DriveEmulatorCore, CorruptOrMalformedFramesAreCountedByReason) {
  emulator::DriveEmulator e;
  e.configure(setup_);
  TestBridge bridge(e);
  dp::IdentityReply id;
  ASSERT_TRUE(bridge.identify(id));
  ASSERT_TRUE(bridge.cycle(cw::kShutdown, 0.0));
  Buffer f = bridge.frame_bytes();
  const std::size_t n = bridge.last_size();
  f[30] ^= 0x10;  // a flipped bit on the wire
  EXPECT_EQ(bridge.raw(f.data(), n).size, 0u);
  EXPECT_EQ(e.stats().count(emulator::DropReason::kBadCrc), 1u);

  // A valid frame for 3 drives on a 4-drive robot.
  dp::TargetFrame three;
  three.sequence = 1000;
  three.drive_count = 3;
  const std::size_t m = dp::encode(three, f.data(), f.size());
  bridge.seal(f.data(), m);
  EXPECT_EQ(bridge.raw(f.data(), m).size, 0u);
  EXPECT_EQ(e.stats().count(emulator::DropReason::kBadDriveCount), 1u);

  // A NaN torque: dropped, never applied.
  dp::TargetFrame bad;
  bad.sequence = 1001;
  bad.drive_count = 4;
  bad.drives[1].torque = std::numeric_limits<double>::quiet_NaN();
  const std::size_t k = dp::encode(bad, f.data(), f.size());
  bridge.seal(f.data(), k);
  EXPECT_EQ(bridge.raw(f.data(), k).size, 0u);
  EXPECT_EQ(e.stats().count(emulator::DropReason::kNonFinite), 1u);
  EXPECT_EQ(e.stats().target_frames, 1u);
  EXPECT_EQ(e.plant().sample(), 1u);
}

TEST_F(DriveEmulatorCore, WatchdogQuickStopsEveryDriveAndEnablingNeedsAFaultReset) {
  emulator::DriveEmulator e;
  e.configure(setup_);
  TestBridge bridge(e);
  dp::IdentityReply id;
  ASSERT_TRUE(bridge.identify(id));
  bridge.enable_all();
  const std::int64_t last = bridge.now_ns - 10 * kMs;  // arrival of the last frame
  EXPECT_EQ(e.watchdog_deadline_ns(), last + 50 * kMs);
  e.tick(last + 50 * kMs);  // exactly the timeout: still fine
  EXPECT_EQ(e.drive(0).state(), DriveState::kOperationEnabled);
  e.tick(last + 51 * kMs);
  EXPECT_EQ(e.stats().watchdog_trips, 1u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(e.drive(i).state(), DriveState::kQuickStopActive);
    EXPECT_EQ(e.drive(i).fault_code(), FaultCode::kWatchdogTimeout);
  }
  // Frames come back, still asking to enable: the drives stay stopped, at zero torque.
  bridge.now_ns = last + 60 * kMs;
  dp::ActualFrame a;
  ASSERT_TRUE(bridge.cycle(cw::kEnableOperation, 0.5, &a));
  EXPECT_EQ(a.drives[0].state, DriveState::kQuickStopActive);
  EXPECT_EQ(a.drives[0].fault_code, FaultCode::kWatchdogTimeout);
  EXPECT_NE(a.drives[0].statusword & sw::kWarningBit, 0);
  EXPECT_EQ(a.drives[0].torque, 0.0);
  ASSERT_TRUE(bridge.cycle(cw::kFaultReset, 0.0, &a));
  EXPECT_EQ(a.drives[0].fault_code, FaultCode::kNone);
  ASSERT_TRUE(bridge.cycle(cw::kEnableOperation, 0.5, &a));
  EXPECT_EQ(a.drives[0].state, DriveState::kOperationEnabled);
  EXPECT_EQ(a.drives[0].torque, 0.5);
  EXPECT_EQ(e.stats().watchdog_trips, 1u);
}

TEST_F(DriveEmulatorCore, WatchdogIsCheckedBeforeALateFrameIsApplied) {
  emulator::DriveEmulator e;
  e.configure(setup_);
  TestBridge bridge(e);
  dp::IdentityReply id;
  ASSERT_TRUE(bridge.identify(id));
  bridge.enable_all();
  bridge.now_ns += 200 * kMs;  // no tick() in between: the frame itself must see the timeout
  dp::ActualFrame a;
  ASSERT_TRUE(bridge.cycle(cw::kEnableOperation, 0.5, &a));
  EXPECT_EQ(a.drives[0].state, DriveState::kQuickStopActive);
  EXPECT_EQ(a.drives[0].torque, 0.0);
}

TEST_F(DriveEmulatorCore, OverTorqueRequestFaultsTheDriveAndAModestExcessIsClamped) {
  emulator::DriveEmulator e;
  e.configure(setup_);
  TestBridge bridge(e);
  dp::IdentityReply id;
  ASSERT_TRUE(bridge.identify(id));
  bridge.enable_all();
  const double limit = id.drives[0].torque_limit;  // 2 N m, ratio 1.5
  dp::ActualFrame a;
  ASSERT_TRUE(bridge.cycle(cw::kEnableOperation, 0.0, &a, {1.2 * limit, 0.0, 0.0, 0.0}));
  EXPECT_EQ(a.drives[0].torque, limit);
  EXPECT_NE(a.drives[0].statusword & sw::kInternalLimitBit, 0);
  EXPECT_EQ(a.drives[1].statusword & sw::kInternalLimitBit, 0);
  ASSERT_TRUE(bridge.cycle(cw::kEnableOperation, 0.0, &a, {0.0, -1.6 * limit, 0.0, 0.0}));
  EXPECT_EQ(a.drives[1].state, DriveState::kFault);
  EXPECT_EQ(a.drives[1].fault_code, FaultCode::kOverTorqueRequest);
  EXPECT_EQ(a.drives[1].torque, 0.0);
  EXPECT_EQ(a.drives[0].state, DriveState::kOperationEnabled);  // the others carry on
  EXPECT_EQ(e.stats().drive_faults, 1u);
}

TEST_F(DriveEmulatorCore, ConfiguredFaultIsRaisedAtItsDriveTime) {
  emulator::TimedInjection fault;
  fault.kind = emulator::TimedInjection::Kind::kRaiseFault;
  fault.drive = 2;
  fault.at = 0.1;  // sample 10 at Ts = 0.01 s
  fault.code = FaultCode::kEncoder;
  setup_.config.injection.timed.push_back(fault);
  emulator::DriveEmulator e;
  e.configure(setup_);
  TestBridge bridge(e);
  dp::IdentityReply id;
  ASSERT_TRUE(bridge.identify(id));
  bridge.enable_all();  // samples 0, 1
  dp::ActualFrame a;
  for (int k = 2; k < 10; ++k) {
    ASSERT_TRUE(bridge.cycle(cw::kEnableOperation, 0.1, &a));
    ASSERT_EQ(a.drives[2].state, DriveState::kOperationEnabled) << "sample " << k;
  }
  ASSERT_TRUE(bridge.cycle(cw::kEnableOperation, 0.1, &a));  // runs [t_10, t_11]
  EXPECT_EQ(a.drives[2].state, DriveState::kFault);
  EXPECT_EQ(a.drives[2].fault_code, FaultCode::kEncoder);
  EXPECT_EQ(a.drives[2].torque, 0.0);
}

TEST_F(DriveEmulatorCore, ControlMessagesInjectFaultsAndFreezeEncoders) {
  emulator::DriveEmulator e;
  e.configure(setup_);
  TestBridge bridge(e);
  dp::IdentityReply id;
  ASSERT_TRUE(bridge.identify(id));
  bridge.enable_all();
  dp::ControlMessage r;
  ASSERT_TRUE(bridge.control(dp::ControlOp::kFreezeEncoder, 0, 0.0, r));
  EXPECT_EQ(r.result, dp::ControlResult::kOk);
  dp::ActualFrame a;
  ASSERT_TRUE(bridge.cycle(cw::kEnableOperation, 0.5, &a));
  const double frozen = a.drives[0].position;
  for (int k = 0; k < 10; ++k) ASSERT_TRUE(bridge.cycle(cw::kEnableOperation, 0.5, &a));
  EXPECT_EQ(a.drives[0].position, frozen);
  EXPECT_EQ(a.drives[0].velocity, 0.0);
  EXPECT_GT(std::abs(e.plant().motor_angles()(0) - frozen), 1e-4);  // the drive did move
  ASSERT_TRUE(bridge.control(dp::ControlOp::kReleaseEncoder, 0, 0.0, r));
  ASSERT_TRUE(bridge.cycle(cw::kEnableOperation, 0.5, &a));
  EXPECT_NE(a.drives[0].position, frozen);

  ASSERT_TRUE(bridge.control(dp::ControlOp::kRaiseFault, 3, 0.0, r));  // now
  EXPECT_EQ(e.drive(3).state(), DriveState::kFault);
  EXPECT_EQ(e.drive(3).fault_code(), FaultCode::kInjected);
  const double later = e.plant().time() + 0.05;
  ASSERT_TRUE(bridge.control(dp::ControlOp::kRaiseFault, 1, later, r,
                             static_cast<std::uint16_t>(FaultCode::kFollowingError)));
  EXPECT_EQ(r.result, dp::ControlResult::kOk);
  EXPECT_EQ(e.drive(1).state(), DriveState::kOperationEnabled);
  for (int k = 0; k < 6; ++k) ASSERT_TRUE(bridge.cycle(cw::kEnableOperation, 0.0, &a));
  EXPECT_EQ(a.drives[1].fault_code, FaultCode::kFollowingError);

  ASSERT_TRUE(bridge.control(dp::ControlOp::kFreezeEncoder, 4, 0.0, r));
  EXPECT_EQ(r.result, dp::ControlResult::kBadDrive);
  ASSERT_TRUE(bridge.control(dp::ControlOp::kSetDropPercent, 0, 101.0, r));
  EXPECT_EQ(r.result, dp::ControlResult::kBadValue);
  ASSERT_TRUE(bridge.control(static_cast<dp::ControlOp>(99), 0, 0.0, r));
  EXPECT_EQ(r.result, dp::ControlResult::kUnknownOp);
  ASSERT_TRUE(bridge.control(dp::ControlOp::kRaiseFault, 0, 0.0, r, 0x1234));
  EXPECT_EQ(r.result, dp::ControlResult::kBadValue);
}

TEST_F(DriveEmulatorCore, ControlMessagesAreRefusedWhenSwitchedOff) {
  setup_.config.control_messages = false;
  emulator::DriveEmulator e;
  e.configure(setup_);
  TestBridge bridge(e);
  dp::ControlMessage r;
  ASSERT_TRUE(bridge.control(dp::ControlOp::kRaiseFault, 0, 0.0, r));
  EXPECT_EQ(r.result, dp::ControlResult::kRefused);
  EXPECT_EQ(e.drive(0).state(), DriveState::kSwitchOnDisabled);
}

TEST_F(DriveEmulatorCore, InjectedDropsAreSeededAndRepeatable) {
  setup_.config.injection.drop_percent = 30.0;
  setup_.config.injection.seed = 42;
  std::vector<bool> answered[2];
  for (auto& run : answered) {
    emulator::DriveEmulator e;
    e.configure(setup_);
    TestBridge bridge(e);
    dp::IdentityReply id;
    ASSERT_TRUE(bridge.identify(id));
    for (int k = 0; k < 200; ++k) run.push_back(bridge.cycle(cw::kShutdown, 0.0));
    EXPECT_EQ(e.stats().count(emulator::DropReason::kInjected) + e.stats().target_frames, 200u);
    // Each lost frame shows as a sequence gap at the next accepted one (the last ones have none).
    const auto trailing =
        static_cast<std::uint64_t>(std::find(run.rbegin(), run.rend(), true) - run.rbegin());
    EXPECT_EQ(e.stats().sequence_gap_frames + trailing,
              e.stats().count(emulator::DropReason::kInjected));
  }
  EXPECT_EQ(answered[0], answered[1]);
  const auto lost = std::count(answered[0].begin(), answered[0].end(), false);
  EXPECT_GT(lost, 40);  // 30 % of 200 = 60, binomial sd 6.5
  EXPECT_LT(lost, 80);
}

TEST_F(DriveEmulatorCore, ReplyInjectionsCorruptDelayOrLoseTheAnswer) {
  setup_.config.injection.corrupt_crc_percent = 100.0;
  setup_.config.injection.delay_ms = 25.0;
  emulator::DriveEmulator e;
  e.configure(setup_);
  TestBridge bridge(e);
  dp::IdentityReply id;
  ASSERT_TRUE(bridge.identify(id));  // the handshake is never corrupted
  const std::int64_t sent = bridge.now_ns;
  EXPECT_FALSE(bridge.cycle(cw::kShutdown, 0.0));
  ASSERT_GT(bridge.last().size, 0u);
  EXPECT_EQ(bridge.last().send_at_ns, sent + 25 * kMs);
  dp::ActualFrame a;
  EXPECT_EQ(dp::decode(bridge.reply_bytes().data(), bridge.last().size, a), DecodeStatus::kBadCrc);
  EXPECT_EQ(e.stats().replies_corrupted, 1u);
  EXPECT_EQ(e.stats().replies_delayed, 1u);

  dp::ControlMessage r;
  ASSERT_TRUE(bridge.control(dp::ControlOp::kClearInjections, 0, 0.0, r));
  ASSERT_TRUE(bridge.control(dp::ControlOp::kSetDropReplyPercent, 0, 100.0, r));
  EXPECT_FALSE(bridge.cycle(cw::kShutdown, 0.0));
  EXPECT_EQ(bridge.last().size, 0u);
  EXPECT_EQ(e.stats().replies_dropped, 1u);
  EXPECT_EQ(e.plant().sample(), 2u);  // the drives ran the sample; only its answer was lost
}

TEST_F(DriveEmulatorCore, ConfirmedNewSessionQuickStopsEnabledDrivesAndTakesOver) {
  emulator::DriveEmulator e;
  e.configure(setup_);
  TestBridge bridge(e);
  dp::IdentityReply id;
  ASSERT_TRUE(bridge.identify(id));
  bridge.enable_all();
  // A restarted bridge (it holds the key) on another port: its request only proposes.
  TestBridge other(e, dp::Endpoint{0x7F000001u, 47096});
  ASSERT_TRUE(other.identify(id));
  EXPECT_EQ(e.drive(0).state(), DriveState::kOperationEnabled);
  EXPECT_EQ(e.session_peer().port, 47098);
  ASSERT_TRUE(bridge.cycle(cw::kEnableOperation, 0.0));  // the running bridge keeps control
  // Its first target frame confirms it: quick stop, and the old peer is foreign now.
  dp::ActualFrame a;
  ASSERT_TRUE(other.cycle(cw::kShutdown, 0.0, &a));
  EXPECT_EQ(a.drives[0].fault_code, FaultCode::kSessionRestart);
  EXPECT_EQ(e.session_peer().port, 47096);
  EXPECT_EQ(e.stats().session_restart_stops, 1u);
  EXPECT_FALSE(bridge.cycle(cw::kEnableOperation, 0.0));
  EXPECT_EQ(e.stats().count(emulator::DropReason::kForeignPeer), 1u);
}

TEST_F(DriveEmulatorCore, BurstOfInvalidFramesFaultsEnabledDrives) {
  emulator::DriveEmulator e;
  e.configure(setup_);
  TestBridge bridge(e);
  dp::IdentityReply id;
  ASSERT_TRUE(bridge.identify(id));
  bridge.enable_all();
  Buffer garbage{};
  garbage.fill(0x55);
  for (int k = 0; k < 9; ++k) bridge.raw(garbage.data(), 72);
  EXPECT_EQ(e.drive(0).state(), DriveState::kOperationEnabled);
  bridge.raw(garbage.data(), 72);  // the 10th in a row
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(e.drive(i).state(), DriveState::kFault);
    EXPECT_EQ(e.drive(i).fault_code(), FaultCode::kLinkErrors);
  }
  EXPECT_EQ(e.stats().link_error_trips, 1u);
  EXPECT_EQ(e.stats().count(emulator::DropReason::kBadCrc), 10u);
}

TEST_F(DriveEmulatorCore, SteadyCyclicExchangeAllocatesNothing) {
  if (!test::malloc_counting_available()) GTEST_SKIP() << "malloc counting unavailable";
  emulator::DriveEmulator e;
  e.configure(setup_);
  TestBridge bridge(e);
  dp::IdentityReply id;
  ASSERT_TRUE(bridge.identify(id));
  bridge.enable_all();
  dp::ActualFrame a;
  int answered = 0;
  std::size_t allocations = 0;
  {
    test::MallocCounter counter;
    for (int k = 0; k < 10; ++k) answered += bridge.cycle(cw::kEnableOperation, 0.2, &a) ? 1 : 0;
    e.tick(bridge.now_ns);
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(answered, 10);
}

TEST(DriveEmulatorConfig, ShippedFileLoadsAndTyposAreRejectedNamingTheKey) {
  const emulator::EmulatorConfig c =
      emulator::load_emulator_config(source_path("config/hardware/emulator.yaml"));
  EXPECT_EQ(c.watchdog_timeout, 0.05);
  EXPECT_NE(c.plant.find("with_drives.yaml"), std::string::npos);
  const std::string file = ::testing::TempDir() + "/drive_emulator_bad.yaml";
  {
    std::FILE* f = std::fopen(file.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("fault_injection:\n  drop_percnt: 3\n", f);
    std::fclose(f);
  }
  try {
    emulator::load_emulator_config(file);
    FAIL() << "the typo was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("fault_injection.drop_percnt: unknown key"),
              std::string::npos)
        << e.what();
  }
  std::remove(file.c_str());
}

TEST(DriveEmulatorConfig, WithoutAConfigFileTheWithDrivesProfileIsFound) {
  const emulator::EmulatorSetup s =
      emulator::load_emulator_setup(source_path("deploy/sim.yaml"), "");
  EXPECT_EQ(s.plant.profile, PlantProfile::kWithDrives);
  EXPECT_EQ(s.initial_pose.size(), 3);
}

}  // namespace
}  // namespace pgpc
