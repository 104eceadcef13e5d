// The drive link's frames (components/drive_protocol): CRC-32, layout, round trips, rejection.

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
  EXPECT_EQ(dp::frame_size(FrameType::kTarget, 4), 88u);
  EXPECT_EQ(dp::frame_size(FrameType::kActual, 4), 184u);
  EXPECT_EQ(dp::frame_size(FrameType::kIdentityRequest, 0), 56u);
  EXPECT_EQ(dp::frame_size(FrameType::kIdentityReply, 4), 176u);
  EXPECT_EQ(dp::frame_size(FrameType::kControl, 0), 56u);
  EXPECT_EQ(dp::frame_size(FrameType::kControlReply, 0), 56u);
  EXPECT_EQ(dp::frame_size(FrameType::kTarget, 8), 136u);
  EXPECT_EQ(dp::kMaxFrameSize, 312u);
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
  ASSERT_EQ(n, 20u + 2 * 12u + 16u + 4u);  // header, drives, MAC, CRC
  const std::vector<std::uint8_t> header(b.begin(), b.begin() + 20);
  const std::vector<std::uint8_t> expected_header = {'P',  'G',  'P',  'C',  2,    1,    2,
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
  dp::IdentityRequest request{0xFFFFFFFEu, {}};
  for (std::size_t i = 0; i < request.nonce.size(); ++i) {
    request.nonce[i] = static_cast<std::uint8_t>(0xA0 + i);
  }
  std::size_t n = dp::encode(request, b.data(), b.size());
  ASSERT_EQ(n, 56u);
  EXPECT_EQ(b[20], 0xA0);  // the nonce right after the header
  dp::IdentityRequest request2;
  ASSERT_EQ(dp::decode(b.data(), n, request2), DecodeStatus::kOk);
  EXPECT_EQ(request2.sequence, request.sequence);
  EXPECT_EQ(request2.nonce, request.nonce);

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
  ASSERT_EQ(n, 176u);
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
  ASSERT_EQ(n, 56u);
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

  EXPECT_EQ(dp::decode(good.data(), 39, f), DecodeStatus::kTooShort);
  EXPECT_EQ(dp::decode(good.data(), n - 1, f), DecodeStatus::kBadCrc);  // a lost byte

  Buffer b = good;
  b[0] = 'X';
  reseal(b.data(), n);
  EXPECT_EQ(dp::decode(b.data(), n, f), DecodeStatus::kBadMagic);

  b = good;
  b[4] = 3;  // a future version (1: the version before sessions)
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

}  // namespace
}  // namespace pgpc
