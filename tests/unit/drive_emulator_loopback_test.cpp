// The drive emulator's server over a real loopback UDP socket.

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
