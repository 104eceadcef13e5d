// The drive link: CRC-32, frame encoding, sequence counters, the per-drive state machine
// (components/drive_protocol), and the drive emulator's core fed frame by frame and over a real
// loopback UDP socket (components/drive_emulator).

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "config/config_node.hpp"
#include "drive_emulator.hpp"
#include "drive_protocol/crc32.hpp"
#include "drive_protocol/drive_state_machine.hpp"
#include "drive_protocol/frames.hpp"
#include "drive_protocol/sequence.hpp"
#include "drive_protocol/udp_socket.hpp"
#include "emulator_server.hpp"
#include "log.hpp"
#include "malloc_counter.hpp"
#include "test_robots.hpp"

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

using Buffer = std::array<std::uint8_t, dp::kMaxFrameSize>;

const std::uint8_t* bytes(const char* s) { return reinterpret_cast<const std::uint8_t*>(s); }

/// Rewrites the CRC trailer after a deliberate edit, so that a test reaches the check behind it.
void reseal(std::uint8_t* frame, std::size_t size) {
  const std::uint32_t crc = dp::crc32(frame, size - dp::kCrcSize);
  for (int i = 0; i < 4; ++i) {
    frame[size - dp::kCrcSize + static_cast<std::size_t>(i)] =
        static_cast<std::uint8_t>((crc >> (8 * i)) & 0xFFu);
  }
}

dp::TargetFrame random_target(std::mt19937_64& rng, int drives) {
  std::uniform_real_distribution<double> torque(-3.0, 3.0);
  dp::TargetFrame f;
  f.sequence = static_cast<std::uint32_t>(rng());
  f.sample = rng();
  f.drive_count = drives;
  for (int i = 0; i < drives; ++i) {
    f.drives[static_cast<std::size_t>(i)] = {static_cast<std::uint16_t>(rng() & 0xFFFFu),
                                             torque(rng)};
  }
  return f;
}

dp::ActualFrame random_actual(std::mt19937_64& rng, int drives) {
  std::uniform_real_distribution<double> real(-10.0, 10.0);
  dp::ActualFrame f;
  f.sequence = static_cast<std::uint32_t>(rng());
  f.sample = rng();
  f.answered_sequence = static_cast<std::uint32_t>(rng());
  f.rx_errors = static_cast<std::uint32_t>(rng());
  f.drive_sample = rng();
  f.drive_count = drives;
  for (int i = 0; i < drives; ++i) {
    dp::DriveActual& d = f.drives[static_cast<std::size_t>(i)];
    d.statusword = static_cast<std::uint16_t>(rng() & 0xFFFFu);
    d.state = static_cast<DriveState>(rng() % dp::kDriveStateCount);
    d.fault_code = FaultCode::kWatchdogTimeout;
    d.position = real(rng);
    d.velocity = real(rng);
    d.torque = real(rng);
  }
  return f;
}

// --- CRC-32 ---

TEST(Crc32, CheckValueOfTheNineDigitsIsCbf43926) {
  EXPECT_EQ(dp::crc32(bytes("123456789"), 9), 0xCBF43926u);
  EXPECT_EQ(dp::crc32(bytes("123456789"), 9), dp::kCrc32Check);
}

TEST(Crc32, EmptyInputGivesZeroAndChunksGiveTheWholeCrc) {
  EXPECT_EQ(dp::crc32(nullptr, 0), 0u);
  std::uint32_t state = dp::kCrc32Init;
  state = dp::crc32_update(state, bytes("1234"), 4);
  state = dp::crc32_update(state, bytes("56789"), 5);
  EXPECT_EQ(state ^ dp::kCrc32XorOut, 0xCBF43926u);
  // Another published value of the same CRC: "The quick brown fox jumps over the lazy dog".
  const char* fox = "The quick brown fox jumps over the lazy dog";
  EXPECT_EQ(dp::crc32(bytes(fox), std::strlen(fox)), 0x414FA339u);
}

// --- Frames ---

TEST(DriveFrames, SizesMatchTheDocumentedTable) {
  EXPECT_EQ(dp::frame_size(FrameType::kTarget, 4), 72u);
  EXPECT_EQ(dp::frame_size(FrameType::kActual, 4), 168u);
  EXPECT_EQ(dp::frame_size(FrameType::kIdentityRequest, 0), 24u);
  EXPECT_EQ(dp::frame_size(FrameType::kIdentityReply, 4), 144u);
  EXPECT_EQ(dp::frame_size(FrameType::kControl, 0), 40u);
  EXPECT_EQ(dp::frame_size(FrameType::kControlReply, 0), 40u);
  EXPECT_EQ(dp::frame_size(FrameType::kTarget, 8), 120u);
  EXPECT_EQ(dp::kMaxFrameSize, 296u);
  EXPECT_EQ(dp::frame_size(FrameType::kTarget, 9), 0u);
  EXPECT_EQ(dp::frame_size(FrameType::kTarget, -1), 0u);
}

TEST(DriveFrames, HeaderAndFieldsAreLittleEndianAtTheDocumentedOffsets) {
  dp::TargetFrame f;
  f.sequence = 0x11223344u;
  f.sample = 0x0102030405060708ull;
  f.drive_count = 2;
  f.drives[0] = {0x000F, 1.0};   // binary64 1.0 = 0x3FF0000000000000
  f.drives[1] = {0xABCD, -2.0};  // binary64 -2.0 = 0xC000000000000000
  Buffer b{};
  const std::size_t n = dp::encode(f, b.data(), b.size());
  ASSERT_EQ(n, 20u + 2 * 12u + 4u);
  const std::vector<std::uint8_t> header(b.begin(), b.begin() + 20);
  const std::vector<std::uint8_t> expected_header = {'P',  'G',  'P',  'C',  1,    1,    2,
                                                     0,    0x44, 0x33, 0x22, 0x11, 0x08, 0x07,
                                                     0x06, 0x05, 0x04, 0x03, 0x02, 0x01};
  EXPECT_EQ(header, expected_header);
  const std::vector<std::uint8_t> drive0(b.begin() + 20, b.begin() + 32);
  EXPECT_EQ(drive0, (std::vector<std::uint8_t>{0x0F, 0x00, 0, 0, 0, 0, 0, 0, 0, 0, 0xF0, 0x3F}));
  EXPECT_EQ(b[32], 0xCD);
  EXPECT_EQ(b[33], 0xAB);
  EXPECT_EQ(b[43], 0xC0);
  const std::uint32_t crc = dp::crc32(b.data(), n - 4);
  EXPECT_EQ(b[n - 4], crc & 0xFFu);
  EXPECT_EQ(b[n - 1], crc >> 24);
}

TEST(DriveFrames, TargetFrameRoundTripIsTheIdentity) {
  std::mt19937_64 rng(7);
  for (int drives : {0, 1, 4, dp::kMaxDrives}) {
    const dp::TargetFrame f = random_target(rng, drives);
    Buffer b{};
    const std::size_t n = dp::encode(f, b.data(), b.size());
    ASSERT_EQ(n, dp::frame_size(FrameType::kTarget, drives));
    dp::TargetFrame g;
    ASSERT_EQ(dp::decode(b.data(), n, g), DecodeStatus::kOk);
    EXPECT_EQ(g.sequence, f.sequence);
    EXPECT_EQ(g.sample, f.sample);
    ASSERT_EQ(g.drive_count, drives);
    for (std::size_t i = 0; i < static_cast<std::size_t>(drives); ++i) {
      EXPECT_EQ(g.drives[i].controlword, f.drives[i].controlword);
      EXPECT_EQ(g.drives[i].torque, f.drives[i].torque);  // bit exact
    }
  }
}

TEST(DriveFrames, ActualFrameRoundTripIsTheIdentity) {
  std::mt19937_64 rng(8);
  for (int drives : {1, 4, dp::kMaxDrives}) {
    const dp::ActualFrame f = random_actual(rng, drives);
    Buffer b{};
    const std::size_t n = dp::encode(f, b.data(), b.size());
    ASSERT_EQ(n, dp::frame_size(FrameType::kActual, drives));
    dp::ActualFrame g;
    ASSERT_EQ(dp::decode(b.data(), n, g), DecodeStatus::kOk);
    EXPECT_EQ(g.sequence, f.sequence);
    EXPECT_EQ(g.sample, f.sample);
    EXPECT_EQ(g.answered_sequence, f.answered_sequence);
    EXPECT_EQ(g.rx_errors, f.rx_errors);
    EXPECT_EQ(g.drive_sample, f.drive_sample);
    ASSERT_EQ(g.drive_count, drives);
    for (std::size_t i = 0; i < static_cast<std::size_t>(drives); ++i) {
      EXPECT_EQ(g.drives[i].statusword, f.drives[i].statusword);
      EXPECT_EQ(g.drives[i].state, f.drives[i].state);
      EXPECT_EQ(g.drives[i].fault_code, f.drives[i].fault_code);
      EXPECT_EQ(g.drives[i].position, f.drives[i].position);
      EXPECT_EQ(g.drives[i].velocity, f.drives[i].velocity);
      EXPECT_EQ(g.drives[i].torque, f.drives[i].torque);
    }
  }
}

TEST(DriveFrames, HandshakeAndControlRoundTripsAreTheIdentity) {
  Buffer b{};
  dp::IdentityRequest request{0xFFFFFFFEu};
  std::size_t n = dp::encode(request, b.data(), b.size());
  ASSERT_EQ(n, 24u);
  dp::IdentityRequest request2;
  ASSERT_EQ(dp::decode(b.data(), n, request2), DecodeStatus::kOk);
  EXPECT_EQ(request2.sequence, request.sequence);

  dp::IdentityReply reply;
  reply.sequence = 77;
  reply.sample = 123456;
  reply.version_major = 0;
  reply.version_minor = 1;
  reply.version_patch = 9;
  reply.sample_time = 0.01;
  reply.watchdog_timeout = 0.05;
  dp::set_robot_name(reply, "a_robot_name_much_longer_than_thirty_one_characters");
  reply.drive_count = 4;
  for (std::size_t i = 0; i < 4; ++i) reply.drives[i] = {20.0 + static_cast<double>(i), 2.0};
  n = dp::encode(reply, b.data(), b.size());
  ASSERT_EQ(n, 144u);
  dp::IdentityReply reply2;
  ASSERT_EQ(dp::decode(b.data(), n, reply2), DecodeStatus::kOk);
  EXPECT_EQ(reply2.sequence, 77u);
  EXPECT_EQ(reply2.sample, 123456u);
  EXPECT_EQ(reply2.version_patch, 9);
  EXPECT_EQ(reply2.sample_time, 0.01);
  EXPECT_EQ(reply2.watchdog_timeout, 0.05);
  EXPECT_EQ(std::string(reply2.robot_name.data()), "a_robot_name_much_longer_than_t");  // 31
  ASSERT_EQ(reply2.drive_count, 4);
  EXPECT_EQ(reply2.drives[3].gear_ratio, 23.0);
  EXPECT_EQ(reply2.drives[3].torque_limit, 2.0);

  dp::ControlMessage c;
  c.sequence = 5;
  c.op = dp::ControlOp::kRaiseFault;
  c.drive = 2;
  c.fault_code = static_cast<std::uint16_t>(FaultCode::kEncoder);
  c.result = dp::ControlResult::kBadDrive;
  c.value = 1.25;
  n = dp::encode(c, FrameType::kControlReply, b.data(), b.size());
  ASSERT_EQ(n, 40u);
  dp::ControlMessage c2;
  FrameType type = FrameType::kControl;
  ASSERT_EQ(dp::decode(b.data(), n, c2, type), DecodeStatus::kOk);
  EXPECT_EQ(type, FrameType::kControlReply);
  EXPECT_EQ(c2.op, c.op);
  EXPECT_EQ(c2.drive, 2);
  EXPECT_EQ(c2.fault_code, c.fault_code);
  EXPECT_EQ(c2.result, dp::ControlResult::kBadDrive);
  EXPECT_EQ(c2.value, 1.25);
}

TEST(DriveFrames, EveryFlippedBitFailsTheCrc) {
  std::mt19937_64 rng(9);
  Buffer b{};
  const std::size_t n = dp::encode(random_target(rng, 4), b.data(), b.size());
  ASSERT_GT(n, 0u);
  for (std::size_t bit = 0; bit < 8 * n; ++bit) {
    Buffer flipped = b;
    flipped[bit / 8] = static_cast<std::uint8_t>(flipped[bit / 8] ^ (1u << (bit % 8)));
    dp::TargetFrame f;
    ASSERT_EQ(dp::decode(flipped.data(), n, f), DecodeStatus::kBadCrc) << "bit " << bit;
  }
}

TEST(DriveFrames, MalformedFramesAreRejectedWithTheirReason) {
  std::mt19937_64 rng(10);
  Buffer good{};
  const std::size_t n = dp::encode(random_target(rng, 4), good.data(), good.size());
  dp::TargetFrame f;

  EXPECT_EQ(dp::decode(good.data(), 23, f), DecodeStatus::kTooShort);
  EXPECT_EQ(dp::decode(good.data(), n - 1, f), DecodeStatus::kBadCrc);  // a lost byte

  Buffer b = good;
  b[0] = 'X';
  reseal(b.data(), n);
  EXPECT_EQ(dp::decode(b.data(), n, f), DecodeStatus::kBadMagic);

  b = good;
  b[4] = 2;  // a future version
  reseal(b.data(), n);
  EXPECT_EQ(dp::decode(b.data(), n, f), DecodeStatus::kBadVersion);

  b = good;
  b[5] = 42;
  reseal(b.data(), n);
  EXPECT_EQ(dp::decode(b.data(), n, f), DecodeStatus::kBadType);

  b = good;
  b[6] = 9;  // more drives than the protocol carries
  reseal(b.data(), n);
  EXPECT_EQ(dp::decode(b.data(), n, f), DecodeStatus::kBadDriveCount);

  b = good;
  b[6] = 3;  // header says 3 drives, body has 4
  reseal(b.data(), n);
  EXPECT_EQ(dp::decode(b.data(), n, f), DecodeStatus::kBadSize);

  dp::TargetFrame nan_frame = random_target(rng, 4);
  nan_frame.drives[2].torque = std::numeric_limits<double>::quiet_NaN();
  std::size_t m = dp::encode(nan_frame, b.data(), b.size());
  EXPECT_EQ(dp::decode(b.data(), m, f), DecodeStatus::kNonFinite);
  nan_frame.drives[2].torque = std::numeric_limits<double>::infinity();
  m = dp::encode(nan_frame, b.data(), b.size());
  EXPECT_EQ(dp::decode(b.data(), m, f), DecodeStatus::kNonFinite);

  // A valid frame of another type.
  dp::ActualFrame actual = random_actual(rng, 4);
  m = dp::encode(actual, b.data(), b.size());
  EXPECT_EQ(dp::decode(b.data(), m, f), DecodeStatus::kBadType);
  // An actual frame with a drive state outside the machine.
  b[dp::kHeaderSize + dp::kActualPrefixSize + 2] = 6;
  reseal(b.data(), m);
  EXPECT_EQ(dp::decode(b.data(), m, actual), DecodeStatus::kBadValue);

  // A frame of a type without drives must say 0 drives.
  m = dp::encode(dp::IdentityRequest{1}, b.data(), b.size());
  b[6] = 1;
  reseal(b.data(), m);
  dp::IdentityRequest request;
  EXPECT_EQ(dp::decode(b.data(), m, request), DecodeStatus::kBadDriveCount);
}

TEST(DriveFrames, EncodeRefusesASmallBufferOrABadDriveCount) {
  std::mt19937_64 rng(11);
  dp::TargetFrame f = random_target(rng, 4);
  Buffer b{};
  EXPECT_EQ(dp::encode(f, b.data(), 71), 0u);
  EXPECT_EQ(dp::encode(f, nullptr, 1000), 0u);
  f.drive_count = 9;
  EXPECT_EQ(dp::encode(f, b.data(), b.size()), 0u);
  dp::ControlMessage c;
  EXPECT_EQ(dp::encode(c, FrameType::kTarget, b.data(), b.size()), 0u);
}

TEST(DriveFrames, EncodeAndDecodeAllocateNothing) {
  if (!test::malloc_counting_available()) GTEST_SKIP() << "malloc counting unavailable";
  std::mt19937_64 rng(12);
  const dp::TargetFrame target = random_target(rng, 4);
  const dp::ActualFrame actual = random_actual(rng, 4);
  dp::IdentityReply identity;
  identity.drive_count = 4;
  Buffer b{};
  dp::TargetFrame target2;
  dp::ActualFrame actual2;
  dp::IdentityReply identity2;
  std::size_t total = 0;
  std::size_t allocations = 0;
  {
    test::MallocCounter counter;
    for (int k = 0; k < 10; ++k) {
      std::size_t n = dp::encode(target, b.data(), b.size());
      total += n + static_cast<std::size_t>(dp::decode(b.data(), n, target2));
      n = dp::encode(actual, b.data(), b.size());
      total += n + static_cast<std::size_t>(dp::decode(b.data(), n, actual2));
      n = dp::encode(identity, b.data(), b.size());
      total += n + static_cast<std::size_t>(dp::decode(b.data(), n, identity2));
      total += dp::crc32(b.data(), n) & 1u;
    }
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_GT(total, 0u);
}

// --- Sequence counters ---

TEST(DriveSequence, CounterWrapsFromTheLargestNumberToZero) {
  dp::SequenceCounter counter(0xFFFFFFFEu);
  EXPECT_EQ(counter.next(), 0xFFFFFFFEu);
  EXPECT_EQ(counter.next(), 0xFFFFFFFFu);
  EXPECT_EQ(counter.next(), 0u);
  EXPECT_EQ(counter.next(), 1u);
}

TEST(DriveSequence, CheckerAcceptsFramesAcrossTheWrap) {
  dp::SequenceChecker checker;
  EXPECT_EQ(checker.check(0xFFFFFFFEu), dp::SequenceVerdict::kFirst);
  EXPECT_EQ(checker.check(0xFFFFFFFFu), dp::SequenceVerdict::kNext);
  EXPECT_EQ(checker.check(0u), dp::SequenceVerdict::kNext);
  EXPECT_EQ(checker.check(1u), dp::SequenceVerdict::kNext);
  EXPECT_EQ(checker.lost(), 0u);
}

TEST(DriveSequence, DuplicateAndOlderFramesAreRejectedAcrossTheWrap) {
  dp::SequenceChecker checker;
  checker.check(0xFFFFFFFFu);
  checker.check(1u);  // 0 was lost
  EXPECT_EQ(checker.lost(), 1u);
  EXPECT_EQ(checker.check(1u), dp::SequenceVerdict::kDuplicate);
  EXPECT_EQ(checker.check(0u), dp::SequenceVerdict::kStale);
  EXPECT_EQ(checker.check(0xFFFFFFFFu), dp::SequenceVerdict::kStale);
  EXPECT_EQ(checker.check(0x80000001u), dp::SequenceVerdict::kStale);  // half the circle back
  EXPECT_EQ(checker.last(), 1u);  // rejected frames leave the history alone
  EXPECT_EQ(checker.check(5u), dp::SequenceVerdict::kGap);
  EXPECT_EQ(checker.lost(), 4u);
  checker.reset();
  EXPECT_EQ(checker.check(0u), dp::SequenceVerdict::kFirst);  // a new session
}

TEST(DriveSequence, DistanceIsSignedModuloTwoToThe32) {
  EXPECT_EQ(dp::sequence_distance(0xFFFFFFFFu, 0u), 1);
  EXPECT_EQ(dp::sequence_distance(0u, 0xFFFFFFFFu), -1);
  EXPECT_EQ(dp::sequence_distance(0u, 0x7FFFFFFFu), 0x7FFFFFFF);
  EXPECT_EQ(dp::sequence_distance(0u, 0x80000000u), -0x80000000LL);
}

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

// --- The drive emulator's core, fed frames directly (no socket, the test's own clock) ---

constexpr std::int64_t kMs = 1000000;

emulator::EmulatorSetup emulator_setup() {
  return emulator::load_emulator_setup(source_path("deploy/sim.yaml"),
                                       source_path("config/hardware/emulator.yaml"));
}

/// A bridge in miniature: numbers its frames and decodes the answers.
class TestBridge {
 public:
  explicit TestBridge(emulator::DriveEmulator& e, dp::Endpoint self = {0x7F000001u, 47098})
      : emulator_(e), self_(self) {}

  emulator::Outgoing raw(const std::uint8_t* data, std::size_t size) {
    return emulator_.handle(data, size, self_, now_ns, reply_.data(), reply_.size());
  }

  bool identify(dp::IdentityReply& out) {
    const std::size_t n =
        dp::encode(dp::IdentityRequest{identity_sequence_.next()}, frame_.data(), frame_.size());
    const emulator::Outgoing o = raw(frame_.data(), n);
    return o.size > 0 && dp::decode(reply_.data(), o.size, out) == DecodeStatus::kOk;
  }

  /// One cycle with `controlword` and `torque` on every drive (or `torques` when given).
  bool cycle(std::uint16_t controlword, double torque, dp::ActualFrame* out = nullptr,
             const std::vector<double>& torques = {}) {
    dp::TargetFrame f;
    f.sequence = sequence_.next();
    f.sample = sample_++;
    f.drive_count = emulator_.drive_count();
    for (int i = 0; i < f.drive_count; ++i) {
      const auto u = static_cast<std::size_t>(i);
      f.drives[u] = {controlword, torques.empty() ? torque : torques[u]};
    }
    last_size_ = dp::encode(f, frame_.data(), frame_.size());
    last_ =
        emulator_.handle(frame_.data(), last_size_, self_, now_ns, reply_.data(), reply_.size());
    now_ns += 10 * kMs;
    if (last_.size == 0) return false;
    dp::ActualFrame a;
    if (dp::decode(reply_.data(), last_.size, a) != DecodeStatus::kOk) return false;
    if (out != nullptr) *out = a;
    return a.answered_sequence == f.sequence && a.sample == f.sample;
  }

  /// Resends the last target frame byte for byte.
  emulator::Outgoing resend() { return raw(frame_.data(), last_size_); }

  bool control(dp::ControlOp op, int drive, double value, dp::ControlMessage& reply,
               std::uint16_t code = 0) {
    dp::ControlMessage c;
    c.sequence = control_sequence_.next();
    c.op = op;
    c.drive = static_cast<std::uint16_t>(drive);
    c.fault_code = code;
    c.value = value;
    const std::size_t n = dp::encode(c, FrameType::kControl, frame_.data(), frame_.size());
    const emulator::Outgoing o = raw(frame_.data(), n);
    FrameType type = FrameType::kControl;
    return o.size > 0 && dp::decode(reply_.data(), o.size, reply, type) == DecodeStatus::kOk &&
           type == FrameType::kControlReply && reply.sequence == c.sequence;
  }

  void enable_all() {
    ASSERT_TRUE(cycle(cw::kShutdown, 0.0));
    dp::ActualFrame a;
    ASSERT_TRUE(cycle(cw::kEnableOperation, 0.0, &a));
    for (int i = 0; i < a.drive_count; ++i) {
      ASSERT_EQ(a.drives[static_cast<std::size_t>(i)].state, DriveState::kOperationEnabled);
    }
  }

  std::int64_t now_ns = 1000 * kMs;
  const emulator::Outgoing& last() const { return last_; }
  const Buffer& reply_bytes() const { return reply_; }
  Buffer& frame_bytes() { return frame_; }
  std::size_t last_size() const { return last_size_; }

 private:
  emulator::DriveEmulator& emulator_;
  dp::Endpoint self_;
  dp::SequenceCounter sequence_, identity_sequence_, control_sequence_;
  std::uint64_t sample_ = 0;
  Buffer frame_{}, reply_{};
  std::size_t last_size_ = 0;
  emulator::Outgoing last_;
};

class DriveEmulatorCore : public ::testing::Test {
 protected:
  void SetUp() override {
    emulator::set_log_quiet(true);
    setup_ = emulator_setup();
  }
  void TearDown() override { emulator::set_log_quiet(false); }
  emulator::EmulatorSetup setup_;
};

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
  EXPECT_TRUE(e.has_session());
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
  reseal(f.data(), n);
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
  EXPECT_EQ(bridge.raw(f.data(), m).size, 0u);
  EXPECT_EQ(e.stats().count(emulator::DropReason::kBadDriveCount), 1u);

  // A NaN torque: dropped, never applied.
  dp::TargetFrame bad;
  bad.sequence = 1001;
  bad.drive_count = 4;
  bad.drives[1].torque = std::numeric_limits<double>::quiet_NaN();
  const std::size_t k = dp::encode(bad, f.data(), f.size());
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

TEST_F(DriveEmulatorCore, NewSessionQuickStopsEnabledDrives) {
  emulator::DriveEmulator e;
  e.configure(setup_);
  TestBridge bridge(e);
  dp::IdentityReply id;
  ASSERT_TRUE(bridge.identify(id));
  bridge.enable_all();
  TestBridge other(e, dp::Endpoint{0x7F000001u, 47096});
  ASSERT_TRUE(other.identify(id));
  EXPECT_EQ(e.drive(0).state(), DriveState::kQuickStopActive);
  EXPECT_EQ(e.drive(0).fault_code(), FaultCode::kSessionRestart);
  EXPECT_EQ(e.session_peer().port, 47096);
  EXPECT_FALSE(bridge.cycle(cw::kEnableOperation, 0.0));  // the old peer is foreign now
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

// --- The emulator over a real loopback socket ---

/// Opens a socket on the first free port of [first, last] on 127.0.0.1.
bool open_in_range(dp::UdpSocket& socket, std::uint16_t first, std::uint16_t last) {
  for (std::uint16_t p = first; p <= last; ++p) {
    try {
      socket.open(dp::Endpoint{0x7F000001u, p});
      return true;
    } catch (const std::system_error&) {
    }
  }
  return false;
}

TEST(DriveEmulatorLoopback, ServerAnswersEveryTargetFrameOverUdp) {
  emulator::set_log_quiet(true);
  const emulator::EmulatorSetup setup = emulator_setup();
  std::unique_ptr<emulator::EmulatorServer> server;
  for (std::uint16_t p = 47050; p < 47060 && !server; ++p) {
    try {
      server = std::make_unique<emulator::EmulatorServer>(setup, dp::Endpoint{0x7F000001u, p});
    } catch (const std::system_error&) {
    }
  }
  ASSERT_TRUE(server) << "no free UDP port in 47050..47059";
  dp::UdpSocket client;
  ASSERT_TRUE(open_in_range(client, 47060, 47069));
  std::atomic<bool> stop{false};
  bool served = false;
  std::thread thread([&] { served = server->run(stop); });

  const dp::Endpoint emulator_at = server->endpoint();
  Buffer tx{}, rx{};
  std::size_t size = 0;
  dp::Endpoint from;
  const auto receive = [&]() {
    return client.receive(rx.data(), rx.size(), size, from, std::chrono::seconds(2));
  };
  ASSERT_EQ(client.send_to(emulator_at, tx.data(),
                           dp::encode(dp::IdentityRequest{1}, tx.data(), tx.size())),
            dp::SocketStatus::kOk);
  ASSERT_EQ(receive(), dp::SocketStatus::kOk);
  dp::IdentityReply id;
  ASSERT_EQ(dp::decode(rx.data(), size, id), DecodeStatus::kOk);
  EXPECT_EQ(from, emulator_at);
  ASSERT_EQ(id.drive_count, 4);

  dp::SequenceCounter sequence(0xFFFFFFF0u);  // crosses the wrap during the run
  dp::SequenceChecker answers;
  std::vector<double> round_trip_us;
  constexpr int kCycles = 300;
  for (int k = 0; k < kCycles; ++k) {
    dp::TargetFrame f;
    f.sequence = sequence.next();
    f.sample = static_cast<std::uint64_t>(k);
    f.drive_count = 4;
    const std::uint16_t word = k == 0 ? cw::kShutdown : cw::kEnableOperation;
    for (auto& d : f.drives) d = {word, 0.05};
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_EQ(client.send_to(emulator_at, tx.data(), dp::encode(f, tx.data(), tx.size())),
              dp::SocketStatus::kOk);
    ASSERT_EQ(receive(), dp::SocketStatus::kOk) << "cycle " << k;
    round_trip_us.push_back(
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    dp::ActualFrame a;
    ASSERT_EQ(dp::decode(rx.data(), size, a), DecodeStatus::kOk);
    ASSERT_EQ(a.answered_sequence, f.sequence);
    ASSERT_EQ(a.sample, f.sample);
    ASSERT_TRUE(dp::accepted(answers.check(a.sequence)));
    if (k > 1) {
      ASSERT_EQ(a.drives[0].state, DriveState::kOperationEnabled);
    }
  }
  stop = true;
  thread.join();
  EXPECT_TRUE(served) << server->error();
  EXPECT_EQ(server->emulator().stats().target_frames, static_cast<std::uint64_t>(kCycles));
  EXPECT_EQ(server->emulator().stats().dropped_total(), 0u);
  EXPECT_EQ(answers.lost(), 0u);
  std::sort(round_trip_us.begin(), round_trip_us.end());
  // Measured, not asserted (STYLE.md: timing belongs to benchmarks).
  RecordProperty("round_trip_p50_us", std::to_string(round_trip_us[kCycles / 2]));
  std::printf(
      "[ loopback ] round trip of one frame (with_drives plant step): p50 %.0f us, "
      "max %.0f us\n",
      round_trip_us[kCycles / 2], round_trip_us.back());
  emulator::set_log_quiet(false);
}

}  // namespace
}  // namespace pgpc
