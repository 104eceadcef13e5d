// The drive emulator's server and the bridge's drive client over a real loopback UDP socket:
// a session and 300 cycles across the sequence wrap, and one bounded attack run: a foreign
// socket sends an unsealed identity request, a replay of the bridge's identity request, replays
// and forgeries (valid CRC) of its target frames while the bridge keeps cycling. Reported as
// attempts / applied / crashed / lost. Ports 47050-47069.

#include "drive_link_support.hpp"
#include "loop/protocol_drives.hpp"

namespace pgpc {
namespace {

namespace dp = drive_protocol;
namespace cw = dp::controlword;
using dp::DriveState;
using namespace pgpc::test_link;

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

/// The emulator server on a thread, a DriveClient on a socket of its own.
class LoopbackLink {
 public:
  explicit LoopbackLink(const emulator::EmulatorSetup& setup, std::uint32_t first_sequence) {
    for (std::uint16_t p = 47050; p < 47060 && !server_; ++p) {
      try {
        server_ = std::make_unique<emulator::EmulatorServer>(setup, dp::Endpoint{0x7F000001u, p});
      } catch (const std::system_error&) {
      }
    }
    if (!server_ || !open_in_range(socket_, 47060, 47069)) return;
    client_.configure(server_->endpoint(), setup.model->arm_count(), setup.key, first_sequence);
    thread_ = std::thread([this] { served_ = server_->run(stop_); });
  }
  ~LoopbackLink() { stop(); }
  bool ok() const { return server_ && socket_.is_open(); }
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }

  /// Sends what the client built into tx and waits (2 s at most) for a datagram it accepts as
  /// `want`; everything else it drops.
  bool exchange(std::size_t n, dp::Received want) {
    last_tx_ = tx_;
    last_size_ = n;
    if (n == 0 ||
        socket_.send_to(client_.drives_endpoint(), tx_.data(), n) != dp::SocketStatus::kOk) {
      return false;
    }
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    while (std::chrono::steady_clock::now() < end) {
      std::size_t size = 0;
      dp::Endpoint from;
      if (socket_.receive(rx_.data(), rx_.size(), size, from, std::chrono::milliseconds(100)) ==
              dp::SocketStatus::kOk &&
          client_.receive(rx_.data(), size, from) == want) {
        return true;
      }
    }
    return false;
  }
  bool identify() {
    return exchange(client_.identity_request(tx_.data(), tx_.size()), dp::Received::kIdentity);
  }
  bool cycle(std::uint64_t k, std::uint16_t word, double torque) {
    std::array<double, dp::kMaxDrives> t{};
    t.fill(torque);
    return exchange(client_.target(k, word, t.data(), tx_.data(), tx_.size()),
                    dp::Received::kActual);
  }

  dp::DriveClient client_;
  std::unique_ptr<emulator::EmulatorServer> server_;
  Buffer tx_{}, rx_{}, last_tx_{};
  std::size_t last_size_ = 0;
  bool served_ = false;

 private:
  dp::UdpSocket socket_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

TEST(DriveEmulatorLoopback, ClientAndServerRunASessionOverUdp) {
  emulator::set_log_quiet(true);
  LoopbackLink link(emulator_setup(), 0xFFFFFFF0u);  // crosses the wrap during the run
  ASSERT_TRUE(link.ok()) << "no free UDP port in 47050..47069";
  ASSERT_TRUE(link.identify());
  ASSERT_EQ(link.client_.identity().drive_count, 4);
  std::vector<double> round_trip_us;
  constexpr int kCycles = 300;
  for (int k = 0; k < kCycles; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_TRUE(link.cycle(static_cast<std::uint64_t>(k),
                           k == 0 ? cw::kShutdown : cw::kEnableOperation, 0.05))
        << "cycle " << k;
    round_trip_us.push_back(
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    if (k > 1) {
      ASSERT_EQ(link.client_.drive(0).state, DriveState::kOperationEnabled);
    }
  }
  link.stop();
  EXPECT_TRUE(link.served_) << link.server_->error();
  EXPECT_EQ(link.server_->emulator().stats().target_frames, static_cast<std::uint64_t>(kCycles));
  EXPECT_EQ(link.server_->emulator().stats().dropped_total(), 0u);
  EXPECT_EQ(link.client_.sequence_gaps_lost(), 0u);
  std::sort(round_trip_us.begin(), round_trip_us.end());
  // Measured, not asserted (STYLE.md: timing belongs to benchmarks).
  RecordProperty("round_trip_p50_us", std::to_string(round_trip_us[kCycles / 2]));
  std::printf(
      "[ loopback ] round trip of one frame (with_drives plant step, MAC both ways): p50 %.0f us, "
      "max %.0f us\n",
      round_trip_us[kCycles / 2], round_trip_us.back());
  emulator::set_log_quiet(false);
}

TEST(DriveEmulatorLoopback, ForeignSocketCannotStopTheDrivesOrTakeOverTheSession) {
  emulator::set_log_quiet(true);
  LoopbackLink link(emulator_setup(), 1);
  ASSERT_TRUE(link.ok()) << "no free UDP port in 47050..47069";
  ASSERT_TRUE(link.identify());
  const Buffer identity_request = link.last_tx_;
  const std::size_t identity_size = link.last_size_;
  std::uint64_t k = 0;
  for (; k < 5; ++k) {
    ASSERT_TRUE(link.cycle(k, link.client_.bring_up_controlword(), 0.0));
  }
  ASSERT_TRUE(link.client_.all_in(DriveState::kOperationEnabled));
  const Buffer target = link.last_tx_;
  const std::size_t target_size = link.last_size_;

  dp::UdpSocket attacker;
  ASSERT_TRUE(open_in_range(attacker, 47060, 47069));
  Buffer frame{};
  int attempts = 0, lost = 0;
  const auto attack = [&](const std::uint8_t* data, std::size_t n) {
    ++attempts;
    attacker.send_to(link.client_.drives_endpoint(), data, n);
    // The bridge keeps cycling right after each attack datagram.
    for (int c = 0; c < 3; ++c, ++k) {
      if (!link.cycle(k, cw::kEnableOperation, 0.05) ||
          link.client_.drive(0).state != DriveState::kOperationEnabled) {
        ++lost;
      }
    }
  };
  // An unsealed identity request (what quick-stopped the drives before sessions).
  attack(frame.data(), dp::encode(dp::IdentityRequest{9, {}}, frame.data(), frame.size()));
  attack(identity_request.data(), identity_size);  // the bridge's own request, replayed
  attack(target.data(), target_size);              // its target frame, replayed
  dp::TargetFrame f;
  ASSERT_EQ(dp::decode(target.data(), target_size, f), DecodeStatus::kOk);
  f.sequence += 100;
  for (auto& d : f.drives) d.torque = 1.9;
  attack(frame.data(), dp::encode(f, frame.data(), frame.size()));  // forged, CRC right
  link.stop();
  const emulator::EmulatorStats& s = link.server_->emulator().stats();
  const int applied = static_cast<int>(s.session_restart_stops + s.sessions - 1);
  const int crashed = link.served_ ? 0 : 1;
  EXPECT_EQ(s.count(emulator::DropReason::kBadMac), 2u);       // unsealed request, forgery
  EXPECT_EQ(s.count(emulator::DropReason::kForeignPeer), 1u);  // the replayed target frame
  EXPECT_EQ(s.session_restart_stops, 0u);
  EXPECT_EQ(s.sessions, 1u);
  EXPECT_EQ(s.target_frames, k);  // exactly the bridge's frames ran
  EXPECT_EQ(lost, 0);
  EXPECT_EQ(crashed, 0);
  std::printf("[ attack   ] udp foreign socket: attempts %d, applied %d, crashed %d, lost %d\n",
              attempts, applied, crashed, lost);
  RecordProperty("udp_attack_attempts", attempts);
  RecordProperty("udp_attack_applied", applied);
  RecordProperty("udp_attack_lost", lost);
  emulator::set_log_quiet(false);
}

bool never_stop() noexcept { return false; }

TEST(DriveEmulatorLoopback, ProtocolDrivesStepAllocatesNothing) {
  if (!test::malloc_counting_available()) GTEST_SKIP() << "malloc counting unavailable";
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
  std::atomic<bool> stop{false};
  std::thread thread([&] { server->run(stop); });

  loop::BridgeConfig config;
  config.drives = server->endpoint().to_string();
  config.local = "127.0.0.1:0";
  config.key = setup.key;
  config.link_timeout = 1.0;  // not what this test is about: a loaded host must not trip it
  dp::ExpectedDrives expected;
  const RobotDescription& robot = setup.model->description();
  expected.drive_count = robot.arm_count();
  for (std::size_t i = 0; i < robot.arms.size(); ++i) {
    expected.gear_ratio[i] = robot.arms[i].gear_ratio;
    expected.torque_limit[i] = robot.arms[i].torque_limit;
  }
  expected.sample_time = setup.deploy.Ts;
  struct Faults final : loop::FaultSink {
    int count = 0;
    void fault(const char*) override { ++count; }
  } faults;
  loop::MonotonicClock clock(&never_stop);
  loop::ProtocolDrives drives;
  drives.open(config, expected, clock, faults);
  drives.handshake("");
  drives.enable();
  loop::DriveReading reading{Eigen::VectorXd::Zero(expected.drive_count),
                             Eigen::VectorXd::Zero(expected.drive_count), Eigen::VectorXd(), true};
  const Eigen::VectorXd torque = Eigen::VectorXd::Constant(expected.drive_count, 0.05);
  drives.start(clock.now_ns());
  std::size_t allocations = 0;
  int valid = 0;
  {
    test::MallocCounter counter;
    for (std::uint64_t k = 0; k < 50; ++k) {
      drives.measure(k, clock.now_ns(), reading);
      valid += reading.valid ? 1 : 0;
      drives.step(k, loop::DriveMode::kTorque, torque, clock.now_ns() + 1000000000);
    }
    allocations = counter.count();
  }
  EXPECT_TRUE(drives.disable());
  stop = true;
  thread.join();
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(valid, 50);
  EXPECT_EQ(faults.count, 0);
  EXPECT_FALSE(drives.failed());
  emulator::set_log_quiet(false);
}

}  // namespace
}  // namespace pgpc
