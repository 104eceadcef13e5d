#pragma once
// The drive emulator on a UDP socket: receives datagrams, hands them to DriveEmulator with
// their CLOCK_MONOTONIC arrival time, sends the answers (holding them back while the delay
// injection asks for it), and runs the watchdog between frames. Single-threaded: run() returns
// when `stop` becomes true (checked at least every kPollPeriod) or on a socket error.

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>

#include "drive_emulator.hpp"
#include "drive_protocol/udp_socket.hpp"

namespace pgpc::emulator {

inline constexpr std::chrono::milliseconds kPollPeriod{20};
/// Answers that may wait for their delayed send at once; beyond, an answer is lost (counted).
inline constexpr std::size_t kMaxDelayedReplies = 128;

struct ServerStats {
  std::uint64_t sent = 0;
  std::uint64_t send_would_block = 0;  ///< the socket buffer was full: answer lost
  std::uint64_t delay_queue_full = 0;  ///< answer lost: too many delayed at once
  std::uint64_t send_errors = 0;       ///< answer lost: sendto failed otherwise
  double run_seconds = 0.0;
  double handle_max_us = 0.0;  ///< longest handle() (one plant sample and its frames)
  double handle_mean_us = 0.0;
  std::uint64_t handled = 0;
};

class EmulatorServer {
 public:
  /// Configures the emulator and binds the socket; throws ConfigError / std::invalid_argument
  /// (bad setup) or std::system_error (the endpoint cannot be bound).
  EmulatorServer(const EmulatorSetup& setup, const drive_protocol::Endpoint& listen);

  /// The bound endpoint (its port resolved when `listen` had port 0).
  const drive_protocol::Endpoint& endpoint() const noexcept { return socket_.local_endpoint(); }

  /// Serves until stop is true: returns true then, false on a socket error (see error()).
  bool run(const std::atomic<bool>& stop);

  const std::string& error() const noexcept { return error_; }
  const DriveEmulator& emulator() const noexcept { return emulator_; }
  const ServerStats& server_stats() const noexcept { return server_stats_; }

  /// The end-of-run stats file (JSON): frames, drops by reason, injections, watchdog trips.
  void write_stats(const std::string& file) const;

 private:
  struct Delayed {
    std::int64_t send_at_ns = 0;
    drive_protocol::Endpoint to;
    std::size_t size = 0;
    std::array<std::uint8_t, drive_protocol::kMaxFrameSize> bytes{};
  };
  void send(const drive_protocol::Endpoint& to, const std::uint8_t* data, std::size_t size);
  void send_due(std::int64_t now_ns);
  bool fail(const char* what, int error);

  DriveEmulator emulator_;
  drive_protocol::UdpSocket socket_;
  std::array<std::uint8_t, 2 * drive_protocol::kMaxFrameSize> rx_{};
  std::array<std::uint8_t, drive_protocol::kMaxFrameSize> tx_{};
  std::array<Delayed, kMaxDelayedReplies> delayed_{};
  std::size_t delayed_head_ = 0, delayed_count_ = 0;
  double handle_total_us_ = 0.0;
  ServerStats server_stats_;
  std::string error_;
};

/// CLOCK_MONOTONIC [ns].
std::int64_t monotonic_ns() noexcept;

}  // namespace pgpc::emulator
