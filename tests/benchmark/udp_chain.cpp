// udp_chain: the sample loop's transport floor (issue 15, point 3). The three processes of the
// sample-bound chain, with raw loopback UDP in place of DDS, each a process of its own:
//
//   owner (the plant's stand-in, the sample clock)  --state k-->    controller stand-in
//   controller stand-in (spins --spin-us)          --force k-->    allocator stand-in
//   allocator stand-in (spins --allocator-spin-us) --command k-->  owner
//
// The owner runs SampleClockLoop's realtime rules (components/loop/sample_clock_loop.cpp): sample
// k at t_k = t0 + k Ts (t0 = start + 2 Ts, CLOCK_MONOTONIC, clock_nanosleep TIMER_ABSTIME), state
// k stamped and sent, command k awaited until t_k + Ts; none by then is a deadline miss; a
// command for an earlier sample is late (counted, dropped); a wake-up more than Ts late is an
// overrun and re-anchors t0. The latency is the plant's: state k stamped -> command k received,
// over the commands that came in time. Datagrams have the CDR sizes of the DDS topics (DriveState,
// GeneralizedForce, DriveCommand; defaults: planar_4rrr, 4 arms, 3 DOF) and are checked on
// receipt (size, magic, kind). As the components do in realtime: SCHED_FIFO 40 and mlockall where
// permitted (--fifo-priority 0 leaves the scheduler alone).
//
//   udp_chain --role owner|controller|allocator --port P [--samples N] [--period-us US]
//             [--spin-us US] [--allocator-spin-us US] [--state-bytes B] [--force-bytes B]
//             [--command-bytes B] [--timeout-s S] [--fifo-priority P] [--out FILE]
//
// Ports on 127.0.0.1: the owner P, the controller P + 1, the allocator P + 2. Start-up: each
// stand-in sends READY to the owner every 50 ms until the owner answers START (sent once both
// are READY, within --timeout-s); the owner sends STOP to both after the last sample. A stand-in
// that hears nothing for --timeout-s exits 1, so no role can hang. --out: the figures as one JSON
// object (the owner's latency, misses, wake-up lateness; a stand-in's counts), written atomically.
// Exit codes: 0 done, 1 a run-time failure (named on stderr), 2 a bad command line or set-up.
// Not a test: nothing here judges a time (tests/benchmark/README.md).

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <exception>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "run/percentiles.hpp"
#include "run/stats_json.hpp"

namespace {

using pgpc::StatsJson;

constexpr std::uint32_t kMagic = 0x50474331;  // "PGC1"
constexpr std::int64_t kHelloPeriodNs = 50'000'000;
constexpr int kStopRepeats = 3;  // loopback rarely drops, but a lost STOP must not cost a timeout
constexpr std::size_t kMaxDatagram = 65507;

enum class Role : std::uint8_t { kOwner, kController, kAllocator };
enum class Kind : std::uint32_t { kReady = 1, kStart, kState, kForce, kCommand, kStop };

const char* to_string(Role r) {
  switch (r) {
    case Role::kOwner:
      return "owner";
    case Role::kController:
      return "controller";
    case Role::kAllocator:
      return "allocator";
  }
  return "?";
}

/// A failure after set-up (exit 1): the message names the call and errno's reason.
struct RunError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string sys_error(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

std::string text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::int64_t now_ns() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);  // cannot fail for CLOCK_MONOTONIC
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

timespec to_timespec(std::int64_t ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  return ts;
}

/// Busy until `until` [CLOCK_MONOTONIC ns]: the controller's or allocator's work.
void spin_until(std::int64_t until) noexcept {
  while (now_ns() < until) {
  }
}

struct Options {
  Role role = Role::kOwner;
  int port = 0;
  std::uint64_t samples = 1000;
  std::int64_t period_ns = 1'000'000;
  std::int64_t spin_ns = 0;            // controller
  std::int64_t allocator_spin_ns = 0;  // allocator
  // CDR sizes (4-byte encapsulation included) of the topics for planar_4rrr: DriveState with
  // q1, dq1 (4 each) and true_pose (3); GeneralizedForce two-step (u, pose and velocity estimate,
  // 3 each); DriveCommand with torque (4) and fm (3).
  std::size_t state_bytes = 132;
  std::size_t force_bytes = 136;
  std::size_t command_bytes = 108;
  std::int64_t timeout_ns = 10'000'000'000;
  int fifo_priority = 40;  // node::kRealtimePriority
  std::string out;
};

/// The fixed head of every datagram; the rest up to the topic's size is padding.
struct Header {
  std::uint32_t magic;
  Kind kind;
  std::uint64_t sample;
  std::int64_t state_stamp_ns;
};
constexpr std::size_t kHeaderBytes = 24;
static_assert(sizeof(Header) == kHeaderBytes, "no padding in the header");

[[noreturn]] void usage(const std::string& why) {
  std::fprintf(stderr,
               "udp_chain: %s\n"
               "usage: udp_chain --role owner|controller|allocator --port P [--samples N]\n"
               "                 [--period-us US] [--spin-us US] [--allocator-spin-us US]\n"
               "                 [--state-bytes B] [--force-bytes B] [--command-bytes B]\n"
               "                 [--timeout-s S] [--fifo-priority P] [--out FILE]\n",
               why.c_str());
  std::exit(2);
}

/// A number in [lo, hi] (a whole one when `whole`), or usage().
double parse_number(const char* flag, const char* arg, double lo, double hi, bool whole = false) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(arg, &end);
  if (errno != 0 || end == arg || *end != '\0' || !(v >= lo && v <= hi) ||
      (whole && v != static_cast<double>(static_cast<std::int64_t>(v)))) {
    usage(std::string(flag) + ": expected " + (whole ? "a whole number" : "a number") + " in [" +
          text(lo) + ", " + text(hi) + "], got '" + arg + "'");
  }
  return v;
}

Options parse(int argc, char** argv) {
  Options o;
  bool have_role = false;
  const auto size_of = [](const char* flag, const char* arg) {
    return static_cast<std::size_t>(
        parse_number(flag, arg, kHeaderBytes, static_cast<double>(kMaxDatagram), true));
  };
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--help" || flag == "-h") usage("the sample loop's chain over raw loopback UDP");
    if (i + 1 >= argc) usage(flag + ": needs a value");
    const char* v = argv[++i];
    if (flag == "--role") {
      const std::string r = v;
      if (r == "owner") {
        o.role = Role::kOwner;
      } else if (r == "controller") {
        o.role = Role::kController;
      } else if (r == "allocator") {
        o.role = Role::kAllocator;
      } else {
        usage("--role: owner, controller or allocator, got '" + r + "'");
      }
      have_role = true;
    } else if (flag == "--port") {
      o.port = static_cast<int>(parse_number("--port", v, 1024, 65533, true));
    } else if (flag == "--samples") {
      o.samples = static_cast<std::uint64_t>(parse_number("--samples", v, 1, 1e8, true));
    } else if (flag == "--period-us") {
      o.period_ns = static_cast<std::int64_t>(parse_number("--period-us", v, 10, 1e7) * 1e3);
    } else if (flag == "--spin-us") {
      o.spin_ns = static_cast<std::int64_t>(parse_number("--spin-us", v, 0, 1e6) * 1e3);
    } else if (flag == "--allocator-spin-us") {
      o.allocator_spin_ns =
          static_cast<std::int64_t>(parse_number("--allocator-spin-us", v, 0, 1e6) * 1e3);
    } else if (flag == "--state-bytes") {
      o.state_bytes = size_of("--state-bytes", v);
    } else if (flag == "--force-bytes") {
      o.force_bytes = size_of("--force-bytes", v);
    } else if (flag == "--command-bytes") {
      o.command_bytes = size_of("--command-bytes", v);
    } else if (flag == "--timeout-s") {
      o.timeout_ns = static_cast<std::int64_t>(parse_number("--timeout-s", v, 0.1, 3600) * 1e9);
    } else if (flag == "--fifo-priority") {
      o.fifo_priority = static_cast<int>(parse_number("--fifo-priority", v, 0, 99, true));
    } else if (flag == "--out") {
      o.out = v;
    } else {
      usage("unknown option '" + flag + "'");
    }
  }
  if (!have_role) usage("--role is required");
  if (o.port == 0) usage("--port is required");
  return o;
}

/// A bound loopback UDP socket, closed on scope exit.
class Socket {
 public:
  explicit Socket(int port) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) throw std::runtime_error(sys_error("socket"));
    const sockaddr_in self = loopback(port);
    if (::bind(fd_, reinterpret_cast<const sockaddr*>(&self), sizeof self) != 0) {
      const std::string why = sys_error(("bind 127.0.0.1:" + std::to_string(port)).c_str());
      ::close(fd_);
      throw std::runtime_error(why);
    }
  }
  ~Socket() { ::close(fd_); }
  Socket(const Socket&) = delete;
  Socket& operator=(const Socket&) = delete;

  static sockaddr_in loopback(int port) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    return a;
  }

  /// The whole datagram or a RunError.
  void send(const sockaddr_in& to, const unsigned char* data, std::size_t size) const {
    for (;;) {
      const ssize_t n =
          ::sendto(fd_, data, size, 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
      if (n == static_cast<ssize_t>(size)) return;
      if (n < 0 && errno == EINTR) continue;
      if (n >= 0) throw RunError("sendto: short datagram (" + std::to_string(n) + " bytes)");
      throw RunError(sys_error("sendto"));
    }
  }

  /// Waits until readable or `until` [CLOCK_MONOTONIC ns]; false at `until`.
  bool wait_until(std::int64_t until) const {
    for (;;) {
      const std::int64_t left = until - now_ns();
      if (left <= 0) return false;
      pollfd p{fd_, POLLIN, 0};
      const timespec timeout = to_timespec(left);
      const int r = ::ppoll(&p, 1, &timeout, nullptr);
      if (r > 0) {
        if ((p.revents & (POLLERR | POLLNVAL)) != 0) throw RunError("ppoll: socket error");
        return true;
      }
      if (r < 0 && errno != EINTR) throw RunError(sys_error("ppoll"));
    }
  }

  /// One waiting datagram into buf (its size; 0 when none waits).
  std::size_t receive(unsigned char* buf, std::size_t capacity) const {
    for (;;) {
      const ssize_t n = ::recv(fd_, buf, capacity, MSG_DONTWAIT);
      if (n >= 0) return static_cast<std::size_t>(n);
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) return 0;
      // A loopback ICMP error (a peer not yet bound) surfaces on a later call: not fatal.
      if (errno == ECONNREFUSED) continue;
      throw RunError(sys_error("recv"));
    }
  }

 private:
  int fd_ = -1;
};

class Chain {
 public:
  explicit Chain(const Options& o)
      : o_(o),
        socket_(o.port + port_offset(o.role)),
        owner_(Socket::loopback(o.port)),
        controller_(Socket::loopback(o.port + 1)),
        allocator_(Socket::loopback(o.port + 2)),
        buffer_(kMaxDatagram + 1) {  // + 1: an oversized datagram shows as one
    if (o.role == Role::kOwner) {
      const auto K = static_cast<std::size_t>(o.samples);
      latency_us_.reserve(K);
      wake_late_us_.reserve(K);
    }
  }

  /// The role's loop; a RunError names what failed.
  void run() {
    if (o_.role == Role::kOwner) {
      run_owner();
    } else {
      run_stand_in();
    }
  }

  StatsJson stats() const {
    StatsJson s;
    s.add_string("role", to_string(o_.role));
    s.add("port", o_.port);
    s.add("state_bytes", static_cast<double>(o_.state_bytes));
    s.add("force_bytes", static_cast<double>(o_.force_bytes));
    s.add("command_bytes", static_cast<double>(o_.command_bytes));
    s.add_string("sched", sched_);
    s.add("memory_locked", memory_locked_ ? 1.0 : 0.0);
    if (o_.role == Role::kOwner) {
      s.add("samples", static_cast<double>(o_.samples));
      s.add("Ts_s", static_cast<double>(o_.period_ns) * 1e-9);
      s.add("loop_latency", pgpc::percentiles(latency_us_));
      s.add("commands", static_cast<double>(commands_));
      s.add("deadline_misses", static_cast<double>(misses_));
      s.add("deadline_misses_per_10k",
            static_cast<double>(misses_) * 1e4 / static_cast<double>(o_.samples));
      s.add("late_commands", static_cast<double>(late_));
      s.add("wake_late", pgpc::percentiles(wake_late_us_));
      s.add("overruns", static_cast<double>(overruns_));
      s.add("loop_wall_s", wall_s_);
    } else {
      s.add("spin_us", static_cast<double>(spin_ns()) * 1e-3);
      s.add("handled", static_cast<double>(handled_));
    }
    s.add("invalid_datagrams", static_cast<double>(invalid_));
    return s;
  }

  /// SCHED_FIFO and mlockall as the components take them in realtime (components/dds/node.cpp).
  void go_realtime() {
    if (o_.fifo_priority > 0) {
      sched_param param{};
      param.sched_priority = o_.fifo_priority;
      if (::sched_setscheduler(0, SCHED_FIFO, &param) == 0) {
        sched_ = "SCHED_FIFO " + std::to_string(o_.fifo_priority);
      } else {
        std::fprintf(stderr, "udp_chain %s: no SCHED_FIFO priority: %s\n", to_string(o_.role),
                     std::strerror(errno));
      }
    }
    // Pages locked as they are touched (MCL_ONFAULT: what the process uses, not every mapping),
    // and only where the lock limit allows all of it: MCL_FUTURE under a small limit would make
    // later allocations fail (the components' rule).
    rlimit limit{};
    const bool unlimited =
        ::getrlimit(RLIMIT_MEMLOCK, &limit) == 0 && limit.rlim_cur == RLIM_INFINITY;
    memory_locked_ =
        (::geteuid() == 0 || unlimited) && ::mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT) == 0;
  }

 private:
  static int port_offset(Role r) { return r == Role::kOwner ? 0 : r == Role::kController ? 1 : 2; }

  std::int64_t spin_ns() const {
    return o_.role == Role::kController  ? o_.spin_ns
           : o_.role == Role::kAllocator ? o_.allocator_spin_ns
                                         : 0;
  }

  std::size_t size_of(Kind k) const {
    switch (k) {
      case Kind::kState:
        return o_.state_bytes;
      case Kind::kForce:
        return o_.force_bytes;
      case Kind::kCommand:
        return o_.command_bytes;
      case Kind::kReady:
      case Kind::kStart:
      case Kind::kStop:
        return kHeaderBytes;
    }
    return 0;
  }

  void send(const sockaddr_in& to, Kind kind, std::uint64_t sample, std::int64_t stamp) {
    const Header h{kMagic, kind, sample, stamp};
    std::memcpy(buffer_.data(), &h, kHeaderBytes);  // the padding keeps whatever it held
    socket_.send(to, buffer_.data(), size_of(kind));
  }

  /// The next valid datagram's header (false when none waits); invalid ones are counted.
  bool next(Header& h) {
    for (;;) {
      const std::size_t n = socket_.receive(buffer_.data(), buffer_.size());
      if (n == 0) return false;
      if (n >= kHeaderBytes) {
        std::memcpy(&h, buffer_.data(), kHeaderBytes);
        const auto k = static_cast<std::uint32_t>(h.kind);
        const bool known = k >= static_cast<std::uint32_t>(Kind::kReady) &&
                           k <= static_cast<std::uint32_t>(Kind::kStop);
        if (h.magic == kMagic && known && n == size_of(h.kind)) return true;
      }
      ++invalid_;
    }
  }

  void run_owner() {
    // Start-up: both stand-ins READY (Header.sample carries the role), then START to both.
    const std::int64_t give_up = now_ns() + o_.timeout_ns;
    unsigned ready = 0;
    Header h{};
    while (ready != 3) {
      if (!socket_.wait_until(give_up)) {
        throw RunError("no READY from the " +
                       std::string((ready & 1U) != 0 ? "allocator" : "controller") + " within " +
                       text(static_cast<double>(o_.timeout_ns) * 1e-9) + " s");
      }
      while (next(h)) {
        if (h.kind == Kind::kReady && (h.sample == 1 || h.sample == 2)) {
          ready |= h.sample == 1 ? 1U : 2U;
        } else {
          ++invalid_;
        }
      }
    }
    send(controller_, Kind::kStart, 0, 0);
    send(allocator_, Kind::kStart, 0, 0);

    const std::int64_t Ts = o_.period_ns;
    const std::int64_t start = now_ns();
    std::int64_t t0 = start + 2 * Ts;
    for (std::uint64_t k = 0; k < o_.samples; ++k) {
      std::int64_t t_k = t0 + static_cast<std::int64_t>(k) * Ts;
      sleep_until(t_k);
      const std::int64_t woke = now_ns();
      record(wake_late_us_, static_cast<double>(woke - t_k) * 1e-3);
      if (woke - t_k > Ts) {  // SampleClockLoop's re-anchoring: the owner itself lost time
        ++overruns_;
        t0 += woke - t_k;
        t_k = woke;
      }
      const std::int64_t stamp = now_ns();
      send(controller_, Kind::kState, k, stamp);
      const std::int64_t until = t_k + Ts;
      bool got = false;
      while (!got && socket_.wait_until(until)) {
        while (!got && next(h)) {
          if (h.kind == Kind::kCommand && h.sample == k && h.state_stamp_ns == stamp) {
            record(latency_us_, static_cast<double>(now_ns() - stamp) * 1e-3);
            ++commands_;
            got = true;
          } else if (h.kind == Kind::kCommand && h.sample < k) {
            ++late_;  // it missed its own deadline, counted there
          } else if (h.kind != Kind::kReady) {
            ++invalid_;
          }
        }
      }
      if (!got) ++misses_;
    }
    wall_s_ = static_cast<double>(now_ns() - start) * 1e-9;
    for (int i = 0; i < kStopRepeats; ++i) {
      send(controller_, Kind::kStop, 0, 0);
      send(allocator_, Kind::kStop, 0, 0);
    }
  }

  void run_stand_in() {
    const bool controller = o_.role == Role::kController;
    const std::uint64_t who = controller ? 1 : 2;
    const Kind in = controller ? Kind::kState : Kind::kForce;
    const Kind out = controller ? Kind::kForce : Kind::kCommand;
    const sockaddr_in& to = controller ? allocator_ : owner_;
    const std::int64_t spin = spin_ns();
    bool started = false;
    std::int64_t heard = now_ns();  // the owner's last datagram (start-up: our start)
    std::int64_t next_hello = heard;
    Header h{};
    for (;;) {
      std::int64_t until = heard + o_.timeout_ns;
      if (!started) {
        if (now_ns() >= next_hello) {
          send(owner_, Kind::kReady, who, 0);
          next_hello += kHelloPeriodNs;
        }
        until = std::min(until, next_hello);
      }
      if (!socket_.wait_until(until)) {
        if (now_ns() < heard + o_.timeout_ns) continue;  // time for the next READY
        throw RunError("nothing received for " + text(static_cast<double>(o_.timeout_ns) * 1e-9) +
                       " s (is the owner running?)");
      }
      while (next(h)) {
        const std::int64_t arrived = now_ns();
        heard = arrived;
        if (h.kind == in) {
          started = true;
          spin_until(arrived + spin);
          send(to, out, h.sample, h.state_stamp_ns);
          ++handled_;
        } else if (h.kind == Kind::kStart) {
          started = true;
        } else if (h.kind == Kind::kStop) {
          return;
        } else {
          ++invalid_;
        }
      }
    }
  }

  static void sleep_until(std::int64_t t) {
    const timespec ts = to_timespec(t);
    for (;;) {
      const int r = ::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
      if (r == 0) return;
      if (r != EINTR) {
        errno = r;
        throw RunError(sys_error("clock_nanosleep"));
      }
    }
  }

  static void record(std::vector<double>& v, double value) noexcept {
    if (v.size() < v.capacity()) v.push_back(value);  // never beyond what was reserved
  }

  const Options o_;
  Socket socket_;
  const sockaddr_in owner_, controller_, allocator_;
  std::vector<unsigned char> buffer_;
  std::vector<double> latency_us_, wake_late_us_;
  std::uint64_t commands_ = 0, misses_ = 0, late_ = 0, overruns_ = 0, handled_ = 0, invalid_ = 0;
  double wall_s_ = 0.0;
  std::string sched_ = "SCHED_OTHER";
  bool memory_locked_ = false;
};

}  // namespace

int main(int argc, char** argv) {
  const Options options = parse(argc, argv);
  const char* role = to_string(options.role);
  std::unique_ptr<Chain> chain;
  try {
    chain = std::make_unique<Chain>(options);
    chain->go_realtime();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "udp_chain %s: %s\n", role, e.what());
    return 2;
  }
  int code = 0;
  try {
    chain->run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "udp_chain %s: %s\n", role, e.what());
    code = 1;
  }
  if (!options.out.empty()) {
    StatsJson s = chain->stats();
    s.add("exit_code", code);
    try {
      s.write(options.out);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "udp_chain %s: %s\n", role, e.what());
      return 1;
    }
  }
  return code;
}
