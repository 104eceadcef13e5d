// The drive client (components/drive_protocol/drive_client.hpp), the bridge's side of the link
// with no I/O, against the emulator core on the test's own clock: handshake, identity check,
// CiA 402 bring-up, receive filtering by reason, the drives' faults, no allocation.

#include "drive_link_support.hpp"

namespace pgpc {
namespace {

namespace dp = drive_protocol;
namespace cw = dp::controlword;
using dp::DriveState;
using dp::Received;
using namespace pgpc::test_link;

dp::ExpectedDrives expected_of(const emulator::EmulatorSetup& setup) {
  dp::ExpectedDrives x;
  const RobotDescription& robot = setup.model->description();
  x.drive_count = robot.arm_count();
  for (std::size_t i = 0; i < robot.arms.size(); ++i) {
    x.gear_ratio[i] = robot.arms[i].gear_ratio;
    x.torque_limit[i] = robot.arms[i].torque_limit;
  }
  x.sample_time = setup.deploy.Ts;
  return x;
}

class DriveClientCore : public DriveEmulatorCore {};

TEST_F(DriveClientCore, HandshakeAndBringUpReachOperationEnabled) {
  emulator::DriveEmulator e;
  e.configure(setup_);
  TestBridge bridge(e);
  dp::IdentityReply id;
  ASSERT_TRUE(bridge.identify(id));
  EXPECT_EQ(dp::identity_mismatch(id, expected_of(setup_)), "");
  EXPECT_EQ(bridge.client().bring_up_controlword(), cw::kShutdown);
  bridge.enable_all();
  EXPECT_EQ(bridge.client().first_not_running(), -1);
  EXPECT_EQ(bridge.client().bring_up_controlword(), cw::kEnableOperation);
  EXPECT_EQ(bridge.client().counters().identity_replies, 1u);
  EXPECT_EQ(bridge.client().counters().actual_accepted, 2u);  // shutdown, enable
}

TEST_F(DriveClientCore, IdentityMismatchNamesWhatDiffersWithBothValues) {
  emulator::DriveEmulator e;
  e.configure(setup_);
  TestBridge bridge(e);
  dp::IdentityReply id;
  ASSERT_TRUE(bridge.identify(id));
  dp::ExpectedDrives x = expected_of(setup_);
  x.gear_ratio[2] = 25.0;
  const std::string gear = dp::identity_mismatch(id, x);
  EXPECT_NE(gear.find("gear ratio of drive 2 (0-based) differs"), std::string::npos) << gear;
  EXPECT_NE(gear.find("25"), std::string::npos) << gear;
  x = expected_of(setup_);
  x.drive_count = 3;
  EXPECT_NE(dp::identity_mismatch(id, x).find("drive count differs"), std::string::npos);
  x = expected_of(setup_);
  x.sample_time = 0.002;
  EXPECT_NE(dp::identity_mismatch(id, x).find("sample time differs"), std::string::npos);
}

TEST_F(DriveClientCore, ReceiveFilteringDropsEachBadDatagramByItsReason) {
  emulator::DriveEmulator e;
  e.configure(setup_);
  TestBridge bridge(e);
  dp::IdentityReply id;
  ASSERT_TRUE(bridge.identify(id));
  const Buffer identity = bridge.reply_bytes();
  const std::size_t identity_size = dp::frame_size(FrameType::kIdentityReply, id.drive_count);
  bridge.enable_all();
  ASSERT_TRUE(bridge.cycle(cw::kEnableOperation, 0.1));
  dp::DriveClient& client = const_cast<dp::DriveClient&>(bridge.client());
  Buffer answer = bridge.reply_bytes();
  const std::size_t n = bridge.last().size;
  // The same answer again: a duplicate. From another address: foreign. A flipped bit: CRC.
  EXPECT_EQ(client.receive(answer.data(), n, TestBridge::kDrivesAt), Received::kDropped);
  EXPECT_EQ(client.receive(answer.data(), n, dp::Endpoint{0x7F000001u, 40000}), Received::kDropped);
  answer[30] ^= 0x10u;
  EXPECT_EQ(client.receive(answer.data(), n, TestBridge::kDrivesAt), Received::kDropped);
  EXPECT_EQ(client.counters().consecutive_errors, 1);
  // An identity reply nobody waits for.
  EXPECT_EQ(client.receive(identity.data(), identity_size, TestBridge::kDrivesAt),
            Received::kDropped);
  // A late answer: target k+1 goes out before the answer to k comes in.
  Buffer frame{};
  std::array<double, dp::kMaxDrives> zero{};
  const std::size_t t1 =
      client.target(100, cw::kEnableOperation, zero.data(), frame.data(), frame.size());
  Buffer answer1{};
  const emulator::Outgoing o1 = e.handle(frame.data(), t1, {0x7F000001u, 47098}, bridge.now_ns,
                                         answer1.data(), answer1.size());
  const std::size_t t2 =
      client.target(101, cw::kEnableOperation, zero.data(), frame.data(), frame.size());
  Buffer answer2{};
  const emulator::Outgoing o2 = e.handle(frame.data(), t2, {0x7F000001u, 47098},
                                         bridge.now_ns + 10 * kMs, answer2.data(), answer2.size());
  EXPECT_EQ(client.receive(answer1.data(), o1.size, TestBridge::kDrivesAt), Received::kDropped);
  EXPECT_EQ(client.receive(answer2.data(), o2.size, TestBridge::kDrivesAt), Received::kActual);
  EXPECT_EQ(client.counters().consecutive_errors, 0);

  const dp::DriveClientCounters& c = client.counters();
  EXPECT_EQ(c.dropped_duplicate, 1u);
  EXPECT_EQ(c.dropped_foreign, 1u);
  EXPECT_EQ(c.dropped_crc, 1u);
  EXPECT_EQ(c.dropped_unexpected, 1u);
  EXPECT_EQ(c.dropped_late, 1u);
  EXPECT_EQ(c.dropped_invalid, 0u);
  EXPECT_EQ(client.actual().sample, 101u);
}

TEST_F(DriveClientCore, AFaultedDriveIsNamedByTheClient) {
  emulator::DriveEmulator e;
  e.configure(setup_);
  TestBridge bridge(e);
  dp::IdentityReply id;
  ASSERT_TRUE(bridge.identify(id));
  bridge.enable_all();
  dp::ControlMessage r;
  ASSERT_TRUE(bridge.control(dp::ControlOp::kRaiseFault, 2, 0.0, r));
  ASSERT_TRUE(bridge.cycle(cw::kEnableOperation, 0.0));
  EXPECT_EQ(bridge.client().first_not_running(), 2);
  EXPECT_EQ(bridge.client().first_in_fault(), 2);
  EXPECT_EQ(bridge.client().drive(2).fault_code, FaultCode::kInjected);
}

TEST_F(DriveClientCore, CyclicExchangeAllocatesNothing) {
  if (!test::malloc_counting_available()) GTEST_SKIP() << "malloc counting unavailable";
  emulator::DriveEmulator e;
  e.configure(setup_);
  TestBridge bridge(e);
  dp::IdentityReply id;
  ASSERT_TRUE(bridge.identify(id));
  bridge.enable_all();
  int answered = 0;
  std::size_t allocations = 0;
  {
    test::MallocCounter counter;
    for (int k = 0; k < 10; ++k) answered += bridge.cycle(cw::kEnableOperation, 0.2) ? 1 : 0;
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(answered, 10);
}

}  // namespace
}  // namespace pgpc
