#pragma once
// Shared by the drive-link unit tests (drive_*_test.cpp): frame helpers, the emulator set-up
// and TestBridge, which plays the bridge against the emulator core on the test's own clock.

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
#include "drive_protocol/drive_client.hpp"
#include "drive_protocol/drive_state_machine.hpp"
#include "drive_protocol/frames.hpp"
#include "drive_protocol/sequence.hpp"
#include "drive_protocol/udp_socket.hpp"
#include "emulator_server.hpp"
#include "log.hpp"
#include "malloc_counter.hpp"
#include "test_robots.hpp"

namespace pgpc::test_link {

namespace dp = drive_protocol;
namespace cw = dp::controlword;
using dp::DecodeStatus;
using dp::DriveState;
using dp::FaultCode;
using dp::FrameType;
using test::source_path;

using test::source_path;

using Buffer = std::array<std::uint8_t, dp::kMaxFrameSize>;

inline const std::uint8_t* bytes(const char* s) { return reinterpret_cast<const std::uint8_t*>(s); }

/// Rewrites the CRC trailer after a deliberate edit, so that a test reaches the check behind it.
inline void reseal(std::uint8_t* frame, std::size_t size) {
  const std::uint32_t crc = dp::crc32(frame, size - dp::kCrcSize);
  for (int i = 0; i < 4; ++i) {
    frame[size - dp::kCrcSize + static_cast<std::size_t>(i)] =
        static_cast<std::uint8_t>((crc >> (8 * i)) & 0xFFu);
  }
}

inline dp::TargetFrame random_target(std::mt19937_64& rng, int drives) {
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

inline dp::ActualFrame random_actual(std::mt19937_64& rng, int drives) {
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

constexpr std::int64_t kMs = 1000000;

inline emulator::EmulatorSetup emulator_setup() {
  return emulator::load_emulator_setup(source_path("deploy/sim.yaml"),
                                       source_path("config/hardware/emulator.yaml"));
}

/// The bridge's side for the emulator tests: the drive client (drive_protocol/drive_client.hpp)
/// builds and judges every frame; this only carries them to DriveEmulator::handle() at now_ns.
class TestBridge {
 public:
  /// Where the emulator "is" for the client (any endpoint: there is no socket).
  static constexpr dp::Endpoint kDrivesAt{0x7F000001u, 47402};

  explicit TestBridge(emulator::DriveEmulator& e, dp::Endpoint self = {0x7F000001u, 47098})
      : emulator_(e), self_(self) {
    client_.configure(kDrivesAt, e.drive_count(), key, 0);
    control_key_.set(dp::derive_key(key, dp::kControlLabel));
  }

  /// The deployment's key: the one the emulator under test was configured with.
  static inline dp::LinkKey key = {};

  /// Seals a frame of the test's own with this bridge's session key (MAC, then CRC).
  void seal(std::uint8_t* frame, std::size_t size) const {
    dp::seal(client_.session_key(), frame, size);
  }

  emulator::Outgoing raw(const std::uint8_t* data, std::size_t size) {
    return emulator_.handle(data, size, self_, now_ns, reply_.data(), reply_.size());
  }

  bool identify(dp::IdentityReply& out) {
    const std::size_t n = client_.identity_request(frame_.data(), frame_.size());
    const emulator::Outgoing o = raw(frame_.data(), n);
    if (o.size == 0 ||
        client_.receive(reply_.data(), o.size, kDrivesAt) != dp::Received::kIdentity) {
      return false;
    }
    out = client_.identity();
    return true;
  }

  /// One cycle with `controlword` and `torque` on every drive (or `torques` when given): true
  /// when the client accepted the answer to this target frame.
  bool cycle(std::uint16_t controlword, double torque, dp::ActualFrame* out = nullptr,
             const std::vector<double>& torques = {}) {
    std::array<double, dp::kMaxDrives> t{};
    for (int i = 0; i < emulator_.drive_count(); ++i) {
      const auto u = static_cast<std::size_t>(i);
      t[u] = torques.empty() ? torque : torques[u];
    }
    last_size_ = client_.target(sample_++, controlword, t.data(), frame_.data(), frame_.size());
    last_ = raw(frame_.data(), last_size_);
    now_ns += 10 * kMs;
    if (last_.size == 0) return false;
    if (client_.receive(reply_.data(), last_.size, kDrivesAt) != dp::Received::kActual) {
      return false;
    }
    if (out != nullptr) *out = client_.actual();
    return true;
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
    dp::seal(control_key_, frame_.data(), n);
    const emulator::Outgoing o = raw(frame_.data(), n);
    FrameType type = FrameType::kControl;
    return o.size > 0 && dp::decode(reply_.data(), o.size, reply, type) == DecodeStatus::kOk &&
           type == FrameType::kControlReply && reply.sequence == c.sequence;
  }

  /// The client's bring-up (shutdown, then enable operation) until every drive is enabled.
  void enable_all() {
    for (int step = 0; step < 4 && !client_.all_in(DriveState::kOperationEnabled); ++step) {
      const bool answered = cycle(client_.bring_up_controlword(), 0.0);
      ASSERT_TRUE(answered);
    }
    ASSERT_TRUE(client_.all_in(DriveState::kOperationEnabled));
  }

  std::int64_t now_ns = 1000 * kMs;
  const emulator::Outgoing& last() const { return last_; }
  const Buffer& reply_bytes() const { return reply_; }
  Buffer& frame_bytes() { return frame_; }
  std::size_t last_size() const { return last_size_; }
  const dp::DriveClient& client() const { return client_; }

 private:
  emulator::DriveEmulator& emulator_;
  dp::Endpoint self_;
  dp::DriveClient client_;
  dp::SequenceCounter control_sequence_;
  dp::MacKey control_key_;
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
    setup_.config.control_messages = true;  // these tests inject faults (the shipped file: off)
    TestBridge::key = setup_.key;
  }
  void TearDown() override { emulator::set_log_quiet(false); }
  emulator::EmulatorSetup setup_;
};

}  // namespace pgpc::test_link
