#include "drive_protocol/udp_socket.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <system_error>

namespace pgpc::drive_protocol {
namespace {

sockaddr_in to_sockaddr(const Endpoint& e) noexcept {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(e.port);
  a.sin_addr.s_addr = htonl(e.address);
  return a;
}

Endpoint from_sockaddr(const sockaddr_in& a) noexcept {
  return Endpoint{ntohl(a.sin_addr.s_addr), ntohs(a.sin_port)};
}

}  // namespace

std::string Endpoint::to_string() const {
  return std::to_string((address >> 24) & 0xFFu) + "." + std::to_string((address >> 16) & 0xFFu) +
         "." + std::to_string((address >> 8) & 0xFFu) + "." + std::to_string(address & 0xFFu) +
         ":" + std::to_string(port);
}

bool parse_endpoint(const std::string& text, Endpoint& out) {
  const std::size_t colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == text.size()) return false;
  const std::string host = text.substr(0, colon);
  const std::string port = text.substr(colon + 1);
  if (port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos) return false;
  const unsigned long p = std::strtoul(port.c_str(), nullptr, 10);
  if (p > 65535) return false;
  in_addr addr{};
  if (host == "localhost") {
    addr.s_addr = htonl(INADDR_LOOPBACK);
  } else if (inet_pton(AF_INET, host.c_str(), &addr) != 1) {
    return false;
  }
  out.address = ntohl(addr.s_addr);
  out.port = static_cast<std::uint16_t>(p);
  return true;
}

const char* to_string(SocketStatus status) noexcept {
  switch (status) {
    case SocketStatus::kOk:
      return "ok";
    case SocketStatus::kTimeout:
      return "timeout";
    case SocketStatus::kInterrupted:
      return "interrupted";
    case SocketStatus::kWouldBlock:
      return "would_block";
    case SocketStatus::kTruncated:
      return "truncated";
    case SocketStatus::kError:
      return "error";
  }
  return "unknown";
}

UdpSocket::~UdpSocket() { close(); }

UdpSocket::UdpSocket(UdpSocket&& other) noexcept
    : fd_(other.fd_), local_(other.local_), last_error_(other.last_error_) {
  other.fd_ = -1;
}

UdpSocket& UdpSocket::operator=(UdpSocket&& other) noexcept {
  if (this != &other) {
    close();
    fd_ = other.fd_;
    local_ = other.local_;
    last_error_ = other.last_error_;
    other.fd_ = -1;
  }
  return *this;
}

void UdpSocket::open(const Endpoint& local) {
  close();
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) throw std::system_error(errno, std::generic_category(), "socket(AF_INET, UDP)");
  const sockaddr_in a = to_sockaddr(local);
  // The sockets API takes every address family through sockaddr*; this cast is its contract.
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    const int e = errno;
    ::close(fd);
    throw std::system_error(e, std::generic_category(), "bind " + local.to_string());
  }
  sockaddr_in bound{};
  socklen_t length = sizeof bound;
  if (::getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &length) != 0) {
    const int e = errno;
    ::close(fd);
    throw std::system_error(e, std::generic_category(), "getsockname " + local.to_string());
  }
  fd_ = fd;
  local_ = from_sockaddr(bound);
}

void UdpSocket::close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

SocketStatus UdpSocket::send_to(const Endpoint& peer, const std::uint8_t* data,
                                std::size_t size) noexcept {
  const sockaddr_in a = to_sockaddr(peer);
  for (;;) {
    const ssize_t n = ::sendto(fd_, data, size, 0, reinterpret_cast<const sockaddr*>(&a), sizeof a);
    if (n >= 0) return SocketStatus::kOk;
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)
      return SocketStatus::kWouldBlock;
    last_error_ = errno;
    return SocketStatus::kError;
  }
}

SocketStatus UdpSocket::receive(std::uint8_t* buffer, std::size_t capacity, std::size_t& size,
                                Endpoint& from, std::chrono::nanoseconds timeout) noexcept {
  bool waited = false;
  for (int attempt = 0; attempt < 8; ++attempt) {
    sockaddr_in a{};
    iovec io{buffer, capacity};
    msghdr message{};
    message.msg_name = &a;
    message.msg_namelen = sizeof a;
    message.msg_iov = &io;
    message.msg_iovlen = 1;
    const ssize_t n = ::recvmsg(fd_, &message, 0);
    if (n >= 0) {
      if ((message.msg_flags & MSG_TRUNC) != 0) return SocketStatus::kTruncated;
      size = static_cast<std::size_t>(n);
      from = from_sockaddr(a);
      return SocketStatus::kOk;
    }
    const int e = errno;
    if (e == EINTR) return SocketStatus::kInterrupted;
    // An ICMP error for an earlier send (no one listening there) is reported once; not fatal.
    if (e == ECONNREFUSED || e == EHOSTUNREACH || e == ENETUNREACH) continue;
    if (e != EAGAIN && e != EWOULDBLOCK) {
      last_error_ = e;
      return SocketStatus::kError;
    }
    if (waited || timeout <= std::chrono::nanoseconds::zero()) return SocketStatus::kTimeout;
    // Nothing queued: wait for the socket to become readable (ppoll: nanosecond timeout).
    pollfd p{fd_, POLLIN, 0};
    const auto ns = timeout.count();
    const timespec t{static_cast<time_t>(ns / 1000000000), static_cast<long>(ns % 1000000000)};
    const int r = ::ppoll(&p, 1, &t, nullptr);
    if (r == 0) return SocketStatus::kTimeout;
    if (r < 0) {
      if (errno == EINTR) return SocketStatus::kInterrupted;
      last_error_ = errno;
      return SocketStatus::kError;
    }
    waited = true;
  }
  return SocketStatus::kTimeout;
}

}  // namespace pgpc::drive_protocol
