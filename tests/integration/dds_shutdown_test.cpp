// SIGTERM sets the stop flag and wakes a Reader blocked in wait().

#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <future>

#include "dds/participant.hpp"
#include "dds/reader.hpp"
#include "dds/shutdown.hpp"
#include "dds_test_support.hpp"

namespace pgpc::dds {
namespace {

using namespace std::chrono_literals;

TEST(DdsShutdown, SigtermWakesAReaderWaitingForData) {
  install_signal_handlers();
  clear_stop_request();
  Participant participant(test_support::test_options(106, Transport::kShm, "shutdown"));
  Reader<DriveCommand> reader(participant);  // no writer: nothing will ever arrive

  constexpr auto kLongTimeout = 30s;
  auto waiting = std::async(std::launch::async, [&] {
    const auto start = std::chrono::steady_clock::now();
    const WaitResult result = reader.wait(kLongTimeout);
    return std::make_pair(result, std::chrono::steady_clock::now() - start);
  });
  ASSERT_EQ(waiting.wait_for(200ms), std::future_status::timeout) << "wait() returned early";
  std::raise(SIGTERM);

  const auto [result, waited] = waiting.get();
  EXPECT_EQ(result, WaitResult::kStopped);
  EXPECT_LT(waited, kLongTimeout) << "the signal did not wake the WaitSet";
  EXPECT_TRUE(stop_requested());
  EXPECT_EQ(stop_signal(), SIGTERM);
  EXPECT_EQ(reader.wait(1s), WaitResult::kStopped);  // stays stopped
  clear_stop_request();
  EXPECT_EQ(reader.wait(10ms), WaitResult::kTimeout);
}

}  // namespace
}  // namespace pgpc::dds
