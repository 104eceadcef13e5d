// The sample-bound topic types are plain (idl/topic_bounds.idl), and with DDS Security off on one
// host their samples travel by data sharing with loans: the writer lends from its shared-memory
// segment and the reader reads the sample there. Domains 210-213 and 218.

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <fstream>
#include <new>
#include <sstream>
#include <string>
#include <type_traits>

#include "component_statusPubSubTypes.h"
#include "dds/detail/endpoint.hpp"
#include "dds/participant.hpp"
#include "dds/reader.hpp"
#include "dds/topics.hpp"
#include "dds/writer.hpp"
#include "dds_test_support.hpp"
#include "drive_commandPubSubTypes.h"
#include "drive_statePubSubTypes.h"
#include "generalized_forcePubSubTypes.h"
#include "referencePubSubTypes.h"

namespace pgpc::dds {
namespace {

using namespace std::chrono_literals;
using test_support::kMatchTimeout;
using test_support::test_options;

// fastddsgen marks the type plain, and the C++ object is exactly the CDR sample: Fast DDS lends
// m_typeSize - 4 bytes (the CDR size after the encapsulation header) for a sample of sizeof(T).
template <typename T, typename TypeSupport>
void expect_plain_without_padding(const char* name) {
  static_assert(std::is_standard_layout_v<T>);
  static_assert(TopicTraits<T>::kPlain);
  TypeSupport type;
  EXPECT_TRUE(type.is_bounded()) << name;
  EXPECT_TRUE(type.is_plain()) << name;
  EXPECT_EQ(sizeof(T) + 4, type.m_typeSize) << name << ": padding, or members not as the IDL";
}

TEST(PlainTypes, TheSampleBoundTypesArePlainAndTheirLayoutIsTheCdrLayout) {
  expect_plain_without_padding<ReferenceWindow, ReferenceWindowPubSubType>("ReferenceWindow");
  expect_plain_without_padding<DriveState, DriveStatePubSubType>("DriveState");
  expect_plain_without_padding<GeneralizedForce, GeneralizedForcePubSubType>("GeneralizedForce");
  expect_plain_without_padding<DriveCommand, DriveCommandPubSubType>("DriveCommand");
  // Strings and an enum, not sample-bound: CDR as before.
  static_assert(!TopicTraits<ComponentStatus>::kPlain);
  EXPECT_FALSE(ComponentStatusPubSubType().is_plain());
}

// The path of the file mapped at `address` in this process ("" when none).
std::string mapping_of(const void* address) {
  const auto a = reinterpret_cast<std::uintptr_t>(address);
  std::ifstream maps("/proc/self/maps");
  std::string line;
  while (std::getline(maps, line)) {
    std::istringstream fields(line);
    std::string range, perms, offset, dev, inode, path;
    fields >> range >> perms >> offset >> dev >> inode >> path;
    const auto dash = range.find('-');
    const std::uintptr_t begin = std::stoull(range.substr(0, dash), nullptr, 16);
    const std::uintptr_t end = std::stoull(range.substr(dash + 1), nullptr, 16);
    if (a >= begin && a < end) return path;
  }
  return {};
}

bool in_data_sharing_segment(const void* address) {
  return mapping_of(address).find("/dev/shm/fast_datasharing") == 0;
}

TEST(PlainTypes, WithSecurityOffOnOneHostTheReaderTakesTheSampleInTheWritersSharedSegment) {
  Participant participant(test_options(210, Transport::kShm, "plain_shm"));
  const TopicProfiles profiles = TopicTraits<DriveState>::profile(TimingMode::kRealtime);
  detail::WriterEndpoint writer(participant, TopicTraits<DriveState>::descriptor(), profiles.writer,
                                "");
  detail::ReaderEndpoint reader(participant, TopicTraits<DriveState>::descriptor(), profiles.reader,
                                "");
  ASSERT_TRUE(writer.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(reader.wait_for_matched(1, kMatchTimeout));
  EXPECT_TRUE(writer.loans());
  EXPECT_TRUE(writer.data_sharing());
  EXPECT_TRUE(reader.data_sharing());

  void* lent = writer.loan();
  ASSERT_NE(lent, nullptr);
  EXPECT_TRUE(in_data_sharing_segment(lent)) << "lent at " << lent << " in " << mapping_of(lent);
  DriveState* state = new (lent) DriveState();
  state->sample(7);
  ASSERT_TRUE(counted(state->q1(), state->q1_count()).assign({0.25, -0.5}));
  ASSERT_TRUE(writer.write_loan(lent));

  const void* taken = nullptr;
  for (int i = 0; i < 50 && reader.take_loan(taken) == TakeResult::kNoData; ++i) {
    reader.wait(100ms);
  }
  ASSERT_NE(taken, nullptr);
  EXPECT_TRUE(in_data_sharing_segment(taken))
      << "taken at " << taken << " in \"" << mapping_of(taken) << "\"";
  const auto* received = static_cast<const DriveState*>(taken);
  EXPECT_EQ(received->sample(), 7u);
  EXPECT_EQ(dds::q1(*received).size(), 2u);
  EXPECT_EQ(dds::q1(*received)[1], -0.5);
  reader.return_loan();
}

// The recorder lags: its KEEP_ALL reader keeps up to 64 untaken samples of a realtime writer
// that keeps 16. A data-sharing reader reads a sample in the writer's pool only when it takes
// it, so the pool must hold what the reader keeps (extra_samples, profiles.xml).
TEST(PlainTypes, ALaggingKeepAllReaderStillTakesEverySampleFromTheWritersPool) {
  Participant participant(test_options(218, Transport::kShm, "plain_lag"));
  Writer<DriveState> writer(participant);  // realtime: KEEP_LAST 16
  Reader<DriveState> recorder(participant, kRecorderReaderProfile);
  ASSERT_TRUE(writer.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(recorder.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(writer.data_sharing());
  ASSERT_TRUE(recorder.data_sharing());

  constexpr std::uint64_t kSamples = 60;
  DriveState state = make_sample<DriveState>();
  for (std::uint64_t k = 0; k < kSamples; ++k) {
    state.sample(k);
    ASSERT_TRUE(dds::q1(state).assign(4, static_cast<double>(k)));
    ASSERT_TRUE(writer.write(state));
  }
  for (std::uint64_t k = 0; k < kSamples; ++k) {
    TakeResult taken = TakeResult::kNoData;
    for (int i = 0; i < 50 && (taken = recorder.take(state)) == TakeResult::kNoData; ++i) {
      recorder.wait(100ms);
    }
    ASSERT_EQ(taken, TakeResult::kSample) << "sample " << k;
    ASSERT_EQ(state.sample(), k);
    ASSERT_EQ(dds::q1(state)[3], static_cast<double>(k)) << "overwritten in the writer's pool";
  }
  EXPECT_EQ(recorder.take(state), TakeResult::kNoData);
}

TEST(PlainTypes, OverUdpTheWriterStillLendsWithoutDataSharing) {
  Participant participant(test_options(211, Transport::kUdp, "plain_udp"));
  Writer<DriveCommand> writer(participant);
  Reader<DriveCommand> reader(participant);
  ASSERT_TRUE(writer.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(reader.wait_for_matched(1, kMatchTimeout));
  EXPECT_TRUE(writer.loans());
  EXPECT_FALSE(writer.data_sharing());
  EXPECT_FALSE(reader.data_sharing());

  DriveCommand sent = make_sample<DriveCommand>();
  sent.sample(3);
  ASSERT_TRUE(dds::torque(sent).assign({1.5, 2.5, -3.5}));
  ASSERT_TRUE(writer.write(sent));
  DriveCommand received = make_sample<DriveCommand>();
  TakeResult taken = TakeResult::kNoData;
  for (int i = 0; i < 50 && (taken = reader.take(received)) == TakeResult::kNoData; ++i) {
    reader.wait(100ms);
  }
  ASSERT_EQ(taken, TakeResult::kSample);
  EXPECT_EQ(received.sample(), 3u);
  ASSERT_EQ(dds::torque(received).size(), 3u);
  EXPECT_EQ(dds::torque(received)[2], -3.5);
}

// A count beyond its array, written past Writer's check (straight through the endpoint, as a
// foreign writer could): the reader drops and counts it, over either transport.
class PlainTypesOutOfBounds : public ::testing::TestWithParam<Transport> {};

TEST_P(PlainTypesOutOfBounds, ReaderDropsAndCountsACountBeyondItsArray) {
  const bool shm = GetParam() == Transport::kShm;
  Participant participant(test_options(shm ? 212 : 213, GetParam(), "plain_bounds"));
  detail::WriterEndpoint raw(participant, TopicTraits<DriveCommand>::descriptor(),
                             TopicTraits<DriveCommand>::kWriterProfile, "");
  Reader<DriveCommand> reader(participant);
  ASSERT_TRUE(raw.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(reader.wait_for_matched(1, kMatchTimeout));

  DriveCommand bad = make_sample<DriveCommand>();
  bad.sample(1);
  bad.torque_count(bounds::kMaxArms + 1);
  ASSERT_TRUE(raw.write(&bad));
  DriveCommand good = make_sample<DriveCommand>();
  good.sample(2);
  ASSERT_TRUE(dds::torque(good).assign(4, 0.5));
  ASSERT_TRUE(raw.write(&good));

  DriveCommand received = make_sample<DriveCommand>();
  TakeResult taken = TakeResult::kNoData;
  for (int i = 0; i < 50 && (taken = reader.take(received)) == TakeResult::kNoData; ++i) {
    reader.wait(100ms);
  }
  EXPECT_EQ(taken, TakeResult::kOutOfBounds);
  for (int i = 0; i < 50 && (taken = reader.take(received)) == TakeResult::kNoData; ++i) {
    reader.wait(100ms);
  }
  ASSERT_EQ(taken, TakeResult::kSample);
  EXPECT_EQ(received.sample(), 2u);
  EXPECT_EQ(reader.out_of_bounds(), 1u);
}

INSTANTIATE_TEST_SUITE_P(Transports, PlainTypesOutOfBounds,
                         ::testing::Values(Transport::kShm, Transport::kUdp),
                         [](const ::testing::TestParamInfo<Transport>& param_info) {
                           return std::string(to_string(param_info.param));
                         });

}  // namespace
}  // namespace pgpc::dds
