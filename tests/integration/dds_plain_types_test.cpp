// The sample-bound topic types are plain (idl/topic_bounds.idl): writers lend samples from their
// pool and readers take them on loan. Domains 211-213.

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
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
