#pragma once
// pgpc_node: what every component executable shares, so that its main() is short glue.
//
//   int main(int argc, char** argv) {
//     return pgpc::node::run({"gpc_controller", kPurpose}, argc, argv, run_controller);
//   }
//   int run_controller(pgpc::node::Node& node) {
//     ... build the core objects from node.deploy() and node.config_file(...)  (throws -> exit 3)
//     node.start_dds();                          // participant, STARTING on pgpc/status
//     dds::Reader<DriveState> states(node.participant()); ...
//     node.wait_for_peers(states, 1); ...        // 30 s, then exit 1 naming the topic
//     node.ready();                              // READY; from here a throw is a fault (exit 1)
//     while (!dds::stop_requested()) { ... }     // stops on a signal or the plant's STOPPED
//     return node::kExitOk;
//   }
//
// The command line (docs: deploy/README.md), identical for every component:
//   <name> --deploy FILE [--config FILE] [--domain N] [--out DIR] [--help]
// Exit codes: 0 clean stop (run done, SIGINT/SIGTERM), 1 run-time fault (watchdog, peer lost,
// start-up timeout), 2 bad command line, 3 bad config (the message names the file and key).
// Logs go to stderr prefixed "[name]" (dds/log.hpp).
//
// pgpc/status as this process sees it: a watcher thread takes every ComponentStatus. The
// components other than the sample clock owner are the kClockClients; any other name is the
// clock owner (plant_simulator or hardware_bridge), so no component needs to know which one
// runs. When the clock owner reports STOPPED, the watcher requests a stop (dds::request_stop)
// unless the component asked to be told instead (the recorder).
//
// Stats: at exit, run() writes --out DIR/<name>.json: state, exit code, the status counters,
// whatever the component added with stat(), and rtps_datagrams: the UDP datagrams the RTPS
// validator passed on (accepted) and dropped, by reason (dds/rtps_validator.hpp). The file is a
// StatsJson and its timings Percentiles (components/run/), as gpc_offline's timing.json is.

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "config/deploy_config.hpp"
#include "dds/clock.hpp"
#include "dds/log.hpp"
#include "dds/participant.hpp"
#include "dds/reader.hpp"
#include "dds/shutdown.hpp"
#include "dds/status_publisher.hpp"
#include "dds/status_readers.hpp"
#include "dds/topics.hpp"
#include "dds/writer.hpp"
#include "run/percentiles.hpp"
#include "run/stats_json.hpp"

namespace pgpc::node {

enum ExitCode : int { kExitOk = 0, kExitFault = 1, kExitUsage = 2, kExitConfig = 3 };

/// The components the sample clock owner waits for (READY) before it starts sample 0. Any
/// other name on pgpc/status is the clock owner itself.
inline constexpr std::array<const char*, 4> kClockClients = {"trajectory_planner", "gpc_controller",
                                                             "drive_allocator", "recorder"};
bool is_clock_client(std::string_view name) noexcept;
/// Every component that joins DDS: the clock clients and the two clock owners. Each has its own
/// identity and permissions (deploy/security/make_security) and its own status partition; a
/// process listens to pgpc/status in the partitions of the others (status_readers.hpp).
inline constexpr std::array<const char*, 6> kComponents = {"trajectory_planner", "gpc_controller",
                                                           "drive_allocator",    "recorder",
                                                           "plant_simulator",    "hardware_bridge"};

/// Start-up: peers matched and every client READY within this, else a fault naming what is
/// missing.
inline constexpr std::chrono::seconds kStartupTimeout{30};
/// Lockstep safety timeout: the plant waits this long for command k; a writer whose KEEP_ALL
/// history stays full this long gives up.
inline constexpr std::chrono::seconds kLockstepTimeout{10};
/// DDS Security: a component of the stack discovered this long ago and still not authenticated
/// during start-up is a fault naming it (Participant::unauthenticated_peers: Fast DDS 2.9.1
/// sometimes stalls a handshake for good); the launcher then starts the run again.
inline constexpr std::chrono::seconds kAuthenticationTimeout{10};
/// Poll period of the loops' waits (how often they look at stop requests and lost peers).
inline constexpr std::chrono::milliseconds kPoll{100};
/// A peer's writer gone for this long, while the clock owner has not said STOPPED: a fault.
inline constexpr std::chrono::seconds kPeerLostGrace{2};

struct Component {
  const char* name;        ///< process name: log prefix, status key, stats file name
  const char* purpose;     ///< one or two lines for --help
  bool has_config = true;  ///< false: --config is refused (the recorder has no file of its own)
  /// In realtime mode, apply the deploy file's `realtime` hygiene (config/deploy_config.hpp,
  /// run/realtime.hpp): SCHED_FIFO (every thread, Fast DDS's included, inherits it) and memory
  /// locked as it is touched, when the process may (root, CAP_SYS_NICE, an unlimited
  /// RLIMIT_MEMLOCK), and every thread pinned to the CPU list (the loop runs in Fast DDS's
  /// receive threads, node::SampleRelay). The loop processes do, the recorder does not.
  bool realtime_priority = true;
};

/// What the realtime hygiene achieved, for the stats file's "realtime" entry.
struct RealtimeApplied {
  int fifo_priority = 0;  ///< 0: normal scheduling
  bool memory_locked = false;
  std::vector<int> loop_cpus;  ///< the CPUs of the process's threads
};

struct CommandLine {
  std::string deploy_file;
  std::string config_file;  ///< empty: the deploy file's entry for this component
  std::optional<std::uint32_t> domain;
  std::string out_dir;  ///< empty: no stats file
};

/// A run-time fault: run() publishes FAULT with the text, logs it and returns 1.
class Fault : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One component's last status as received on pgpc/status.
struct StatusView {
  std::string name;
  ComponentState state = STATE_STARTING;
  std::uint64_t samples = 0;
  std::uint64_t dropped = 0;
  std::uint64_t deadline_misses = 0;
  std::uint64_t last_sample = 0;
  std::string fault;
};

class Node;

/// Parses the command line (--help: usage, exit 0; bad: exit 2), sets the log prefix, installs
/// the signal handlers, loads the deploy file (bad: exit 3) and calls body. Maps what body
/// throws to the exit codes: before ready(), any exception is a bad config (3); after it, a
/// fault (1). Writes the stats file, then the Node goes (STOPPED on pgpc/status unless FAULT).
int run(const Component& component, int argc, char** argv, const std::function<int(Node&)>& body);

class Node {
 public:
  Node(const Component& component, CommandLine command_line, DeployConfig deploy);
  ~Node();
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  const char* name() const noexcept { return component_.name; }
  const CommandLine& command_line() const noexcept { return command_line_; }
  const DeployConfig& deploy() const noexcept { return deploy_; }
  bool lockstep() const noexcept { return deploy_.timing == TimingMode::kLockstep; }
  /// Ts and command_timeout of the deploy file.
  std::chrono::nanoseconds sample_period() const noexcept;
  std::chrono::nanoseconds command_timeout() const noexcept;
  /// --config if given, else `deploy_entry` (this component's file in the deploy file).
  const std::string& config_file(const std::string& deploy_entry) const noexcept;
  /// The DDS domain: --domain if given, else dds.domain_id.
  std::uint32_t domain() const noexcept;

  // --- Start-up ---------------------------------------------------------------------------

  /// Creates the participant (domain, dds.qos_profiles, dds.transport, DDS Security with this
  /// component's files in security.dir unless security.enabled is false), the status publisher
  /// (STARTING) and the status watcher. Call once, after the core objects are configured.
  /// Throws ConfigError naming dds.qos_profiles when Fast DDS rejects the profiles, and
  /// security.dir (and the file) when a security file is missing or refused.
  void start_dds();
  dds::Participant& participant();
  dds::StatusPublisher& status();

  /// Waits until `endpoint` has at least `count` peers, within what is left of
  /// kStartupTimeout (counted from start_dds()). Throws Fault naming the topic on timeout.
  template <typename Endpoint>
  void wait_for_peers(const Endpoint& endpoint, std::size_t count) {
    wait_for_peers_impl(Endpoint::topic_name(), count, [&endpoint, count](auto timeout) {
      return endpoint.wait_for_matched(count, timeout);
    });
  }
  /// READY on pgpc/status. From here on an exception is a run-time fault (exit 1).
  void ready();
  /// RUNNING (once; later calls do nothing).
  void running();
  /// FAULT with `reason` on pgpc/status and in the log.
  void fault(const std::string& reason);
  /// STOPPED on pgpc/status, then waits (up to 1 s) until the readers acknowledged it.
  void stopped();

  // --- pgpc/status as seen by this process ------------------------------------------------

  /// The clock owner's start condition: every name READY (or further) within what is left of
  /// kStartupTimeout. Throws Fault naming the missing ones on timeout.
  void wait_until_ready(const std::vector<std::string>& names);
  /// True once the clock owner reported STOPPED.
  bool clock_stopped() const noexcept { return clock_stopped_.load(); }
  /// The samples the clock owner reported with its STOPPED (how many it ran); 0 before.
  std::uint64_t clock_samples() const noexcept { return clock_samples_.load(); }
  /// Default true: the clock owner's STOPPED requests a stop. The recorder sets false and
  /// polls clock_stopped(), to drain what is still in flight.
  void set_stop_with_clock(bool stop) noexcept { stop_with_clock_.store(stop); }
  /// Called (from the watcher thread, or from the caller of ready()/running()/fault()/stopped()
  /// for this component's own status) whenever a component's state or fault text changes.
  /// Set before start_dds().
  void on_status_change(std::function<void(const StatusView&)> callback);

  // --- The loop ---------------------------------------------------------------------------

  /// Counts a dropped inbound message (StatusPublisher::count_dropped) and logs why, at most
  /// once a second (with the number left unlogged). Allocation-free.
  void drop(const char* format, ...) noexcept PGPC_PRINTF_FORMAT(2, 3);
  /// A warning from the loop, logged at most once a second (with the number left unlogged).
  /// Allocation-free.
  void warn_throttled(const char* format, ...) noexcept PGPC_PRINTF_FORMAT(2, 3);
  /// Call when a wait timed out: if `matched` is 0 for kPeerLostGrace while the clock owner has
  /// not said STOPPED, throws Fault("peer lost: no writer on <topic>").
  void check_peer(std::size_t matched, const char* topic);
  /// Writes a sample. Lockstep: retries while the KEEP_ALL history is full, up to
  /// kLockstepTimeout (then throws Fault), or until a stop is requested (returns false).
  /// Realtime: one try; false (logged, rate-limited) if Fast DDS refused it.
  template <typename T>
  bool publish(dds::Writer<T>& writer, const T& sample) {
    const std::uint64_t refused = writer.out_of_bounds();
    if (writer.write(sample)) return true;
    if (writer.out_of_bounds() != refused) {
      publish_failed(dds::Writer<T>::topic_name(), "a sequence exceeds its IDL bound");
      return false;
    }
    return publish_retry([&writer, &sample] { return writer.write(sample); },
                         dds::Writer<T>::topic_name());
  }

  /// Before a writer goes: waits (up to 1 s) until every matched reader acknowledged every
  /// sample, so the last sample of a run is not lost with the writer (with the shm transport
  /// a reader that had not yet taken it in lost it otherwise; measured on 2.9.1).
  template <typename T>
  void flush(const dds::Writer<T>& writer) {
    if (!writer.wait_for_acknowledgments(std::chrono::milliseconds(1000))) {
      dds::log_warn("%s: not every reader acknowledged the last samples", writer.topic_name());
    }
  }

  // --- Stats file -------------------------------------------------------------------------

  /// Adds "key": value to <name>.json (numbers; non-finite ones are written as null).
  void stat(const std::string& key, double value);
  /// Adds "key": {"p50_us", "p90_us", "p99_us", "p99_9_us", "max_us"} (run/stats_json.hpp).
  void stat(const std::string& key, const Percentiles& p);
  /// Writes --out DIR/<name>.json (nothing without --out).
  void write_stats(int exit_code) const;

 private:
  friend int run(const Component&, int, char**, const std::function<int(Node&)>&);

  void wait_for_peers_impl(const char* topic, std::size_t count,
                           const std::function<bool(std::chrono::milliseconds)>& wait);
  bool publish_retry(const std::function<bool()>& write, const char* topic);
  void publish_failed(const char* topic, const char* why) noexcept;
  /// log_warn at most once a second per limiter; counts what it left out.
  struct Throttle {
    std::atomic<std::int64_t> last_ns{0};
    std::atomic<std::uint64_t> skipped{0};
  };
  static void throttled_warn(Throttle& throttle, const char* text) noexcept;
  void watch_status();
  void take_statuses();
  void notify_own();
  std::chrono::milliseconds startup_left() const;
  /// Throws Fault if a component of the stack has waited kAuthenticationTimeout for its
  /// authentication handshake with this one.
  void check_authentication() const;

  Component component_;
  CommandLine command_line_;
  DeployConfig deploy_;
  bool configured_ = false;  // ready() was called: exceptions are faults from here

  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::StatusPublisher> status_;
  std::unique_ptr<dds::StatusReaders> status_reader_;
  std::chrono::steady_clock::time_point startup_deadline_{};

  // Watcher thread and what it saw.
  std::thread watcher_;
  std::atomic<bool> watching_{false};
  mutable std::mutex statuses_mutex_;
  std::condition_variable statuses_changed_;
  std::map<std::string, StatusView> statuses_;
  std::atomic<bool> clock_stopped_{false};
  std::atomic<std::uint64_t> clock_samples_{0};
  std::atomic<bool> stop_with_clock_{true};
  std::function<void(const StatusView&)> on_status_change_;
  mutable std::mutex own_mutex_;  // guards own_fault_ and own_notified_
  std::string own_fault_;
  std::optional<ComponentState> own_notified_;

  // Rate limits of drop() and publish_failed() (hot path: atomics only).
  Throttle drop_throttle_;
  Throttle publish_throttle_;
  Throttle warn_throttle_;
  // check_peer(): when the peer went missing (0: it is there).
  std::int64_t peer_lost_since_ns_ = 0;
  bool running_ = false;

  StatsJson stats_;  ///< what the component added with stat(), in its order
  RealtimeApplied realtime_applied_;
};

/// The hot path of a clock client in Fast DDS's receive thread, in both timing modes (and the
/// plant's in lockstep): a sample is taken, handled and answered where it arrived
/// (dds::Reader::set_on_data), not handed to the component's thread through a WaitSet, which
/// costs a thread wake-up (a context switch) per hop. The receive threads inherit the process's
/// SCHED_FIFO priority and CPU list (the deploy file's `realtime`).
///
///   SampleRelay relay([&] {                     // take, compute, one try at write()
///     while (forces.take(force) == kSample) { ...; if (!commands.write(command)) return false; }
///     return true;
///   });
///   relay.attach(forces);
///   relay.serve([&] { node.publish(commands, command); ... }, [&] { node.check_peer(...); });
///
/// `work` must not wait for DDS traffic: the receive thread that runs it also takes the
/// acknowledgements and the other readers' samples. So it tries write() once; when that fails
/// (a KEEP_ALL history full: the recorder lags), `work` returns false and the sample goes to
/// serve(), which publishes it from the component's thread (node.publish retries) and then runs
/// `work` again. Meanwhile callbacks do nothing (lockstep: no further input comes before the
/// answer; realtime writers are best-effort or KEEP_LAST and never wait). `work` runs one call at
/// a time, in a callback's thread or serve()'s. Declare the relay in a block that ends before the
/// component flushes its writers: its destructor detaches the readers, so no callback runs
/// `work` once serve() returned.
class SampleRelay {
 public:
  explicit SampleRelay(std::function<bool()> work) : work_(std::move(work)) {}
  /// Detaches every attached reader: no callback runs once this returns.
  ~SampleRelay();
  SampleRelay(const SampleRelay&) = delete;
  SampleRelay& operator=(const SampleRelay&) = delete;

  /// Runs `work` from `reader`'s callback (and once at once for samples already waiting). The
  /// reader must outlive the relay (declare it first).
  template <typename Reader>
  void attach(Reader& reader) {
    detach_.push_back([&reader] { reader.set_on_data({}); });
    reader.set_on_data([this] { on_data(); });
    on_data();  // what came before
  }
  /// The component's thread until a stop is requested or `work` calls finish(): `publish` for
  /// what `work` handed over, `idle` after every kPoll without (peer and timeout checks, one at a
  /// time with `work`; it may throw, or call finish()). Rethrows what `work` threw in a callback
  /// (that also requests a stop).
  void serve(const std::function<void()>& publish, const std::function<void()>& idle);
  /// From `work` or `idle`: the run is over; serve() returns, callbacks do nothing.
  void finish() noexcept;

 private:
  void on_data() noexcept;
  void drain() noexcept;  ///< with mutex_ held

  std::function<bool()> work_;
  std::vector<std::function<void()>> detach_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool handed_ = false;  ///< a sample waits for serve() to publish it
  bool finished_ = false;
  std::atomic<bool> dirty_{false};  ///< a callback came that `work` has not seen yet
  std::exception_ptr failure_;
};

}  // namespace pgpc::node
