// The drive link's sequence counters and the wrap rule (components/drive_protocol).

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

}  // namespace
}  // namespace pgpc
