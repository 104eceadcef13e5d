// The hot path of a consumer, wait() then take() into a sample preallocated by make_sample(),
// allocates nothing once warm, Fast DDS included. The writer side allocates nothing outside
// DataWriter::write; what Fast DDS allocates inside it is measured and reported.
//
// MallocCounter counts the whole process, Fast DDS's own threads included, so each sample ends
// with the writer seeing the reader's acknowledgment: no traffic is then in flight when the next
// counted window starts, and the window covers the caller's work alone. (After the take: a
// data-sharing reader acknowledges only what it took.) With data sharing the take itself sends
// that acknowledgement, which Fast DDS's SHM transport allocates for: reported, below.

#include <gtest/gtest.h>

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <iostream>
#include <ostream>
#include <string>

#include "dds/participant.hpp"
#include "dds/reader.hpp"
#include "dds/topics.hpp"
#include "dds/writer.hpp"
#include "dds_test_support.hpp"
#include "malloc_counter.hpp"

namespace pgpc::dds {
namespace {

using namespace std::chrono_literals;

struct TransportCase {
  std::uint32_t domain_id;
  Transport transport;
};

// Names the case in ctest's test list instead of a hex dump.
void PrintTo(const TransportCase& c, std::ostream* os) {
  *os << to_string(c.transport) << " on domain " << c.domain_id;
}

class TakeAllocation : public ::testing::TestWithParam<TransportCase> {};

TEST_P(TakeAllocation, WaitAndTakeIntoAPreallocatedSampleAllocateNothingAfterWarmUp) {
  if (!pgpc::test::malloc_counting_available()) GTEST_SKIP() << "malloc counting unavailable here";
  Participant participant(
      test_support::test_options(GetParam().domain_id, GetParam().transport, "allocation"));
  Writer<DriveState> writer(participant);
  Reader<DriveState> reader(participant);
  ASSERT_TRUE(writer.wait_for_matched(1, test_support::kMatchTimeout));
  ASSERT_TRUE(reader.wait_for_matched(1, test_support::kMatchTimeout));

  DriveState sent = make_sample<DriveState>();
  dds::q1(sent).assign(bounds::kMaxArms, 0.1);
  dds::dq1(sent).assign(bounds::kMaxArms, -0.2);
  dds::true_pose(sent).assign(bounds::kMaxDof, 0.3);
  DriveState received = make_sample<DriveState>();

  constexpr std::uint64_t kWarmUp = 20;
  constexpr std::uint64_t kMeasured = 200;
  std::size_t wait_allocations = 0;
  std::size_t take_allocations = 0;
  std::size_t write_allocations = 0;
  std::size_t write_own_allocations = 0;
  for (std::uint64_t k = 0; k < kWarmUp + kMeasured; ++k) {
    const bool measured = k >= kWarmUp;
    sent.sample(k);
    dds::q1(sent)[0] = static_cast<double>(k);
    {
      pgpc::test::MallocCounter counter;
      ASSERT_TRUE(writer.write(sent));
      if (measured) write_allocations += counter.count();
      if (measured) write_own_allocations += counter.own_count();
    }
    WaitResult waited = WaitResult::kTimeout;
    TakeResult taken = TakeResult::kNoData;
    {
      pgpc::test::MallocCounter counter;
      waited = reader.wait(1s);
      if (measured) wait_allocations += counter.count();
    }
    {
      pgpc::test::MallocCounter counter;
      taken = reader.take(received);
      if (measured) take_allocations += counter.count();
    }
    ASSERT_EQ(waited, WaitResult::kReady) << "sample " << k;
    ASSERT_EQ(taken, TakeResult::kSample) << "sample " << k;
    ASSERT_EQ(received.sample(), k);
    ASSERT_EQ(dds::q1(received)[0], static_cast<double>(k));
    ASSERT_EQ(dds::q1(received).size(), bounds::kMaxArms);
    ASSERT_EQ(dds::true_pose(received).size(), bounds::kMaxDof);
    // After the take: a data-sharing reader acknowledges a sample only once it took it.
    ASSERT_TRUE(writer.wait_for_acknowledgments(5000ms)) << "sample " << k;
  }
  if (reader.data_sharing()) {
    // Data sharing (shm, security off): the reader acknowledges a sample when it is taken
    // (StatefulReader::change_removed_by_history -> send_acknack), and Fast DDS 2.9's SHM
    // transport allocates in copy_to_shared_buffer for that ACKNACK: 6 per take here, inside
    // Fast DDS (found with gdb). Reported, and bounded so that a change on our side shows.
    std::cout << "[ info     ] shm (data sharing): take() allocated " << take_allocations
              << " times over " << kMeasured << " samples, in Fast DDS's acknowledgement\n";
    RecordProperty("take_allocations", static_cast<int>(take_allocations));
    EXPECT_LE(take_allocations, 8u * kMeasured);
  } else {
    EXPECT_EQ(take_allocations, 0u) << "over " << kMeasured << " takes";
  }
  EXPECT_EQ(wait_allocations, 0u) << "over " << kMeasured << " waits";
  EXPECT_EQ(write_own_allocations, 0u)
      << "over " << kMeasured << " writes, outside DataWriter::write";
  std::cout << "[ info     ] " << to_string(GetParam().transport) << ": write() allocated "
            << write_allocations << " times over " << kMeasured << " samples\n";
  RecordProperty("write_allocations", static_cast<int>(write_allocations));
}

INSTANTIATE_TEST_SUITE_P(Transports, TakeAllocation,
                         ::testing::Values(TransportCase{107, Transport::kShm},
                                           TransportCase{108, Transport::kUdp}),
                         [](const ::testing::TestParamInfo<TransportCase>& param_info) {
                           return std::string(to_string(param_info.param.transport));
                         });

}  // namespace
}  // namespace pgpc::dds
