#pragma once
// A small UDP socket for the drive link (POSIX; IPv4). Non-blocking; receive() waits with a
// poll timeout, so a loop stays responsive to a stop request without threads or signals.
// open() may throw (set-up); send_to() and receive() are noexcept, allocate nothing and
// return a status.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>

namespace pgpc::drive_protocol {

/// An IPv4 address and UDP port, both in host byte order.
struct Endpoint {
  std::uint32_t address = 0x7F000001u;  ///< 127.0.0.1
  std::uint16_t port = 0;

  /// "a.b.c.d:port".
  std::string to_string() const;
  bool operator==(const Endpoint& other) const noexcept {
    return address == other.address && port == other.port;
  }
  bool operator!=(const Endpoint& other) const noexcept { return !(*this == other); }
};

/// Parses "ADDR:PORT": ADDR a dotted quad or "localhost", PORT 0..65535 (0: any free port when
/// binding). False (out unchanged) for anything else.
bool parse_endpoint(const std::string& text, Endpoint& out);

enum class SocketStatus : std::uint8_t {
  kOk,
  kTimeout,      ///< nothing arrived within the timeout
  kInterrupted,  ///< a signal arrived while waiting (check your stop flag)
  kWouldBlock,   ///< send: the socket buffer is full, the datagram was not sent
  kTruncated,    ///< receive: the datagram was larger than the buffer; it is discarded
  kError,        ///< see UdpSocket::last_error()
};

const char* to_string(SocketStatus status) noexcept;

class UdpSocket {
 public:
  UdpSocket() = default;
  ~UdpSocket();
  UdpSocket(UdpSocket&& other) noexcept;
  UdpSocket& operator=(UdpSocket&& other) noexcept;
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  /// Creates a non-blocking datagram socket bound to `local` (port 0: an ephemeral port).
  /// Throws std::system_error naming the endpoint when the socket cannot be made or bound.
  void open(const Endpoint& local);
  void close() noexcept;
  bool is_open() const noexcept { return fd_ >= 0; }
  /// The bound address (with the port chosen by the system when opened with port 0).
  const Endpoint& local_endpoint() const noexcept { return local_; }

  /// Sends one datagram.
  SocketStatus send_to(const Endpoint& peer, const std::uint8_t* data, std::size_t size) noexcept;

  /// Waits at most `timeout` (0: just looks) for one datagram; on kOk `size` and `from` are
  /// set. A signal ends the wait with kInterrupted.
  SocketStatus receive(std::uint8_t* buffer, std::size_t capacity, std::size_t& size,
                       Endpoint& from, std::chrono::nanoseconds timeout) noexcept;

  /// errno of the last kError.
  int last_error() const noexcept { return last_error_; }
  int native_handle() const noexcept { return fd_; }

 private:
  int fd_ = -1;
  Endpoint local_;
  int last_error_ = 0;
};

}  // namespace pgpc::drive_protocol
