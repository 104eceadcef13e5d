// Writer -> Reader over real DDS in one process: content, bounds, lockstep delivery, status.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <ostream>
#include <thread>
#include <vector>

#include "dds/participant.hpp"
#include "dds/reader.hpp"
#include "dds/status_publisher.hpp"
#include "dds/topics.hpp"
#include "dds/writer.hpp"
#include "dds_test_support.hpp"

namespace pgpc::dds {
namespace {

using namespace std::chrono_literals;
using test_support::kMatchTimeout;
using test_support::test_options;

// Takes the next sample, waiting up to 5 s for it.
template <typename T>
TakeResult wait_and_take(Reader<T>& reader, T& sample) {
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (std::chrono::steady_clock::now() < deadline) {
    const TakeResult result = reader.take(sample);
    if (result != TakeResult::kNoData) return result;
    reader.wait(100ms);
  }
  return TakeResult::kNoData;
}

struct TransportCase {
  std::uint32_t domain_id;
  Transport transport;
};

// Names the case in ctest's test list instead of a hex dump.
void PrintTo(const TransportCase& c, std::ostream* os) {
  *os << to_string(c.transport) << " on domain " << c.domain_id;
}

class DriveCommandRoundTrip : public ::testing::TestWithParam<TransportCase> {};

TEST_P(DriveCommandRoundTrip, ReaderGetsEveryFieldTheWriterSent) {
  Participant participant(test_options(GetParam().domain_id, GetParam().transport, "round_trip"));
  Writer<DriveCommand> writer(participant);
  Reader<DriveCommand> reader(participant);
  ASSERT_TRUE(writer.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(reader.wait_for_matched(1, kMatchTimeout));

  DriveCommand sent = make_sample<DriveCommand>();
  sent.sample(42);
  sent.stamp_ns(1'234'567'890'123);
  sent.state_stamp_ns(1'234'567'000'000);
  dds::torque(sent).assign({0.5, -1.25, 3.0, -0.0625});
  sent.allocation_status(7);
  ASSERT_TRUE(writer.write(sent));

  DriveCommand received = make_sample<DriveCommand>();
  ASSERT_EQ(wait_and_take(reader, received), TakeResult::kSample);
  EXPECT_EQ(received.sample(), 42u);
  EXPECT_EQ(received.stamp_ns(), 1'234'567'890'123);
  EXPECT_EQ(received.state_stamp_ns(), 1'234'567'000'000);
  const ConstCounted torque = dds::torque(received);
  EXPECT_EQ(std::vector<double>(torque.begin(), torque.end()),
            (std::vector<double>{0.5, -1.25, 3.0, -0.0625}));
  EXPECT_EQ(received.allocation_status(), 7u);
  EXPECT_EQ(reader.take(received), TakeResult::kNoData);
}

INSTANTIATE_TEST_SUITE_P(Transports, DriveCommandRoundTrip,
                         ::testing::Values(TransportCase{100, Transport::kShm},
                                           TransportCase{101, Transport::kUdp}),
                         [](const ::testing::TestParamInfo<TransportCase>& param_info) {
                           return std::string(to_string(param_info.param.transport));
                         });

TEST(DdsWriter, RefusesACountBeyondItsArraysBound) {
  Participant participant(test_options(102, Transport::kShm, "bounds"));
  Writer<DriveCommand> commands(participant);
  Writer<ReferenceWindow> references(participant);

  DriveCommand command = make_sample<DriveCommand>();
  EXPECT_FALSE(dds::torque(command).assign(bounds::kMaxArms + 1, 0.0));  // the view refuses
  command.torque_count(bounds::kMaxArms + 1);                            // a raw count
  EXPECT_FALSE(commands.write(command));
  ASSERT_TRUE(dds::torque(command).assign(bounds::kMaxArms, 0.0));
  EXPECT_TRUE(commands.write(command));

  ReferenceWindow window = make_sample<ReferenceWindow>();
  window.w_count(bounds::kMaxWindow + 1);
  EXPECT_FALSE(references.write(window));
  ASSERT_TRUE(dds::w(window).assign(bounds::kMaxWindow, 0.0));
  EXPECT_TRUE(references.write(window));

  // Fast DDS itself would send this one: a count is just an integer to it.
  Writer<GeneralizedForce> forces(participant);
  GeneralizedForce force = make_sample<GeneralizedForce>();
  ASSERT_TRUE(dds::u(force).assign(2, 0.0));
  force.pose_estimate_count(2 * bounds::kMaxDof);
  EXPECT_FALSE(forces.write(force));

  EXPECT_EQ(commands.out_of_bounds(), 1u);
  EXPECT_EQ(references.out_of_bounds(), 1u);
  EXPECT_EQ(forces.out_of_bounds(), 1u);
}

// Lockstep: the plant writes state k only after command k-1 came back, so with KEEP_LAST 1
// on both topics no sample can be overwritten before it is taken.
TEST(DdsLockstep, KeepLastOneLosesNoSampleWhenTheProducerWaitsForTheReply) {
  constexpr std::uint64_t kSamples = 500;
  Participant participant(test_options(103, Transport::kShm, "lockstep"));
  Writer<DriveState> state_writer(participant);
  Reader<DriveState> state_reader(participant);
  Writer<DriveCommand> command_writer(participant);
  Reader<DriveCommand> command_reader(participant);
  ASSERT_TRUE(state_writer.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(command_writer.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(state_reader.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(command_reader.wait_for_matched(1, kMatchTimeout));

  std::vector<std::uint64_t> answered;
  std::thread allocator([&] {
    DriveState state = make_sample<DriveState>();
    DriveCommand command = make_sample<DriveCommand>();
    while (answered.size() < kSamples) {
      if (wait_and_take(state_reader, state) != TakeResult::kSample) return;
      answered.push_back(state.sample());
      command.sample(state.sample());
      const ConstCounted q1 = dds::q1(state);
      dds::torque(command).assign(q1.begin(), q1.end());
      if (!command_writer.write(command)) return;
    }
  });

  DriveState state = make_sample<DriveState>();
  DriveCommand command = make_sample<DriveCommand>();
  std::uint64_t replies = 0;
  for (std::uint64_t k = 0; k < kSamples; ++k) {
    state.sample(k);
    dds::q1(state).assign({static_cast<double>(k), 0.5});
    ASSERT_TRUE(state_writer.write(state));
    ASSERT_EQ(wait_and_take(command_reader, command), TakeResult::kSample) << "sample " << k;
    ASSERT_EQ(command.sample(), k);
    ASSERT_EQ(dds::torque(command)[0], static_cast<double>(k));
    ++replies;
  }
  allocator.join();
  EXPECT_EQ(replies, kSamples);
  ASSERT_EQ(answered.size(), kSamples);
  for (std::uint64_t k = 0; k < kSamples; ++k) EXPECT_EQ(answered[k], k);
}

// The lockstep reference profile is KEEP_ALL: a planner that runs ahead is held back by its
// write() (which fails after max_blocking_time, to be retried) instead of losing windows.
TEST(DdsLockstep, ReferenceLockstepProfileHoldsThePlannerBackInsteadOfDropping) {
  constexpr std::uint64_t kWindows = 300;
  Participant participant(test_options(104, Transport::kShm, "reference"));
  constexpr TopicProfiles kLockstep = TopicTraits<ReferenceWindow>::profile(TimingMode::kLockstep);
  Writer<ReferenceWindow> writer(participant, kLockstep.writer);
  Reader<ReferenceWindow> reader(participant, kLockstep.reader);
  ASSERT_TRUE(writer.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(reader.wait_for_matched(1, kMatchTimeout));

  std::atomic<bool> give_up{false};
  std::atomic<std::uint64_t> refused{0};
  std::thread planner([&] {
    ReferenceWindow window = make_sample<ReferenceWindow>();
    window.dof(3);
    window.horizon(64);
    dds::w(window).assign(192, 0.25);
    for (std::uint64_t k = 0; k < kWindows && !give_up; ++k) {
      window.sample(k);
      window.last(k + 1 == kWindows);
      while (!writer.write(window) && !give_up) ++refused;  // the reader holds 64 unread
    }
  });
  struct JoinOnExit {
    std::atomic<bool>& give_up;
    std::thread& thread;
    ~JoinOnExit() {
      give_up = true;
      thread.join();
    }
  } join_on_exit{give_up, planner};

  // A slow controller: it falls behind the planner, so the planner must be blocked.
  ReferenceWindow window = make_sample<ReferenceWindow>();
  for (std::uint64_t expected = 0; expected < kWindows; ++expected) {
    ASSERT_EQ(wait_and_take(reader, window), TakeResult::kSample) << "window " << expected;
    ASSERT_EQ(window.sample(), expected);
    if (expected % 100 == 99) std::this_thread::sleep_for(200ms);
  }
  EXPECT_TRUE(window.last());
  EXPECT_GT(refused.load(), 0u) << "the planner was never held back: the test proved nothing";
}

TEST(DdsStatus, ALateReaderSeesTheCurrentStateOfEveryComponent) {
  Participant participant(test_options(105, Transport::kShm, "status"));
  StatusPublisher controller(participant, "gpc_controller", 100ms);
  StatusPublisher allocator(participant, "drive_allocator", 100ms);
  controller.set_state(STATE_READY);
  controller.count_sample(17);
  controller.count_dropped();
  controller.set_state(STATE_RUNNING);
  allocator.set_fault("torque limit exceeded on arm 2");

  // Joins after the changes; every component's partition ("*").
  Reader<ComponentStatus> launcher(participant, TopicTraits<ComponentStatus>::kReaderProfile, "*");
  ASSERT_TRUE(launcher.wait_for_matched(2, kMatchTimeout));

  ComponentStatus status;
  ComponentState controller_state = STATE_STARTING;
  ComponentState allocator_state = STATE_STARTING;
  std::string fault;
  std::uint64_t last_sample = 0;
  std::uint64_t dropped = 0;
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while ((controller_state != STATE_RUNNING || allocator_state != STATE_FAULT) &&
         std::chrono::steady_clock::now() < deadline) {
    launcher.wait(100ms);
    while (launcher.take(status) == TakeResult::kSample) {
      if (status.name() == "gpc_controller") {
        controller_state = status.state();
        last_sample = status.last_sample();
        dropped = status.dropped();
      } else if (status.name() == "drive_allocator") {
        allocator_state = status.state();
        fault = status.fault().to_string();
      }
    }
  }
  EXPECT_EQ(controller_state, STATE_RUNNING);
  EXPECT_EQ(last_sample, 17u);
  EXPECT_EQ(dropped, 1u);
  EXPECT_EQ(allocator_state, STATE_FAULT);
  EXPECT_EQ(fault, "torque limit exceeded on arm 2");
}

}  // namespace
}  // namespace pgpc::dds
