#pragma once
// DriveBackend = the robot's drives (or the drive_emulator) over the drive protocol
// (components/drive_protocol/README.md) on UDP: the I/O around the no-I/O DriveClient.
//
// Start-up (open, handshake, enable; before the loop): identity request (a session under the
// pre-shared key of bridge.yaml's key_file: drive_protocol/README.md); the reply must match
// the robot (drive count, every gear ratio and torque limit, Ts) else ConfigError naming what
// differs; a drive in fault (or with a latched code) at start: LinkError (the operator resets
// it). enable(): shutdown, then enable operation on every drive within handshake_timeout.
// Per sample: measure() gives the drives' readings from the actual frame answering target k-1
// (a short grace, Ts/10, for one that missed t_k), valid = fresh, every drive enabled and the
// link up; step() clamps the torques to the limits (counted), sends target k (quick stop in
// the safe state or once the link is lost) and receives the answer until t_k+1.
// Link watchdog: no valid actual frame for link_timeout, or max_consecutive_link_errors invalid
// datagrams in a row -> FAULT, DriveState invalid from then on, quick stop on every drive.
// A drive that reports a fault or leaves operation-enabled -> FAULT naming the drive (0-based)
// and its code (hex), quick stop on every drive, step() returns kStop.
// disable(): shutdown, then disable voltage (each answered, or 0.1 s); says whether the drives
// confirmed it.

#include <array>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>

#include "bridge_config.hpp"
#include "clock.hpp"
#include "drive_backend.hpp"
#include "drive_protocol/drive_client.hpp"
#include "drive_protocol/udp_socket.hpp"

namespace pgpc::loop {

/// The link failed at start-up (no answer, a drive in fault, the socket): a run-time fault.
class LinkError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ProtocolDrives final : public DriveBackend {
 public:
  using StatFn = std::function<void(const std::string& key, double value)>;

  /// Opens the socket (LinkError when it cannot be bound). clock and faults outlive this.
  void open(const BridgeConfig& config, const drive_protocol::ExpectedDrives& expected,
            Clock& clock, FaultSink& faults);
  /// Identity request and reply, checked against `expected` (ConfigError naming what differs,
  /// `against` appended), then the drives' state (LinkError for a drive in fault).
  void handshake(const std::string& against);
  /// Every drive to operation-enabled within handshake_timeout (LinkError otherwise).
  void enable();
  /// Shutdown, then disable voltage (0.1 s each for the answer); nothing if never enabled.
  /// True when clean: both answered and every drive switch-on-disabled (or in fault, which
  /// applies no torque either); the result is kept (disabled_cleanly()).
  bool disable() noexcept;
  bool disabled_cleanly() const noexcept { return disabled_cleanly_; }

  void start(std::int64_t t0_ns) noexcept override;
  void on_overrun(std::int64_t now_ns) noexcept override;
  void measure(std::uint64_t k, std::int64_t now_ns, DriveReading& out) noexcept override;
  BackendStatus step(std::uint64_t k, DriveMode mode,
                     const Eigen::Ref<const Eigen::VectorXd>& torque,
                     std::int64_t until_ns) noexcept override;
  const char* safe_action() const noexcept override { return "quick stop on every drive"; }

  /// The link was lost or a drive faulted: the run failed.
  bool failed() const noexcept { return link_lost_ || drive_fault_; }
  const drive_protocol::DriveClient& client() const noexcept { return client_; }
  /// The link's figures (frames, drops by reason, the link watchdog, the drives' final states).
  void report(const StatFn& stat) const;

 private:
  void send_target(std::uint64_t k, std::uint16_t controlword, const double* torque) noexcept;
  bool receive_actual(std::uint64_t k, std::int64_t until_ns) noexcept;
  bool exchange(std::uint16_t controlword, std::int64_t timeout_ns) noexcept;
  bool check_drives(std::uint64_t k) noexcept;
  void trip_link(std::uint64_t k, const char* why) noexcept;
  void fault(const char* reason) noexcept;
  std::string drive_states() const;

  BridgeConfig config_;
  drive_protocol::ExpectedDrives expected_;
  Clock* clock_ = nullptr;
  FaultSink* faults_ = nullptr;
  drive_protocol::UdpSocket link_;
  drive_protocol::DriveClient client_;
  std::array<std::uint8_t, drive_protocol::kMaxFrameSize> tx_{}, rx_{};
  std::array<double, drive_protocol::kMaxDrives> torque_{};
  std::int64_t Ts_ = 0, link_timeout_ = 0;
  std::uint64_t aux_sample_ = 1u << 30;  // sample numbers of the exchanges outside the cycle
  bool enabled_ = false;
  bool disabled_cleanly_ = true;
  bool fresh_ = true;
  std::int64_t last_actual_ns_ = 0;
  std::uint64_t clamped_ = 0, missing_actual_ = 0, invalid_states_ = 0;
  bool link_lost_ = false;
  std::uint64_t link_sample_ = 0;
  bool drive_fault_ = false;
  int drive_fault_index_ = 0;
  std::uint16_t drive_fault_code_ = 0;
  std::uint64_t drive_fault_sample_ = 0;
};

}  // namespace pgpc::loop
