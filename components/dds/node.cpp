#include "dds/node.hpp"

#include "config/atomic_file.hpp"

#include "config/json_text.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "config/config_node.hpp"
#include "dds/crypto_cache.hpp"
#include "run/loop_pass.hpp"
#include "run/realtime.hpp"

namespace pgpc::node {
namespace {

using Clock = std::chrono::steady_clock;

/// A stop was requested while starting up: a clean stop, exit 0.
struct StopDuringStartup {};

std::string usage(const Component& c) {
  std::string text = std::string("usage: ") + c.name + " --deploy FILE" +
                     (c.has_config ? " [--config FILE]" : "") +
                     " [--domain N] [--out DIR] [--help]\n  " + c.purpose +
                     "\n"
                     "  --deploy FILE  deployment file (e.g. deploy/sim.yaml): robot, Ts, timing,\n"
                     "                 command_timeout, dds, processes.<name>.config\n";
  if (c.has_config) {
    text += "  --config FILE  this component's config file (default: the deploy file's entry)\n";
  }
  text +=
      "  --domain N     DDS domain id 0..232 (default: dds.domain_id)\n"
      "  --out DIR      write the end-of-run stats to DIR/" +
      std::string(c.name) +
      ".json\n"
      "exit codes: 0 clean stop, 1 run-time fault, 2 bad command line, 3 bad config\n";
  return text;
}

/// Parses the command line; returns an error text ("" when fine) and sets `help`.
std::string parse(const Component& c, int argc, char** argv, CommandLine& cli, bool& help) {
  help = false;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      help = true;
      return "";
    }
    const bool takes_value =
        arg == "--deploy" || arg == "--domain" || arg == "--out" || (arg == "--config");
    if (!takes_value) return "unknown argument '" + arg + "'";
    if (arg == "--config" && !c.has_config) {
      return std::string("--config: ") + c.name + " has no config file of its own";
    }
    if (i + 1 >= argc) return arg + " needs a value";
    const std::string value = argv[++i];
    if (arg == "--deploy") {
      cli.deploy_file = value;
    } else if (arg == "--config") {
      cli.config_file = value;
    } else if (arg == "--out") {
      cli.out_dir = value;
    } else {
      char* end = nullptr;
      const long domain = std::strtol(value.c_str(), &end, 10);
      if (value.empty() || *end != '\0' || domain < 0 || domain > 232) {
        return "--domain: must be an integer in [0, 232], got '" + value + "'";
      }
      cli.domain = static_cast<std::uint32_t>(domain);
    }
  }
  if (cli.deploy_file.empty()) return "--deploy FILE is required";
  return "";
}

StatusView view_of(const ComponentStatus& m) {
  StatusView v;
  v.name = m.name().to_string();
  v.state = m.state();
  v.samples = m.samples();
  v.dropped = m.dropped();
  v.deadline_misses = m.deadline_misses();
  v.last_sample = m.last_sample();
  v.fault = m.fault().to_string();
  return v;
}

}  // namespace

bool is_clock_client(std::string_view name) noexcept {
  return std::find(kClockClients.begin(), kClockClients.end(), name) != kClockClients.end();
}

// ---------------------------------------------------------------------------------------------

int run(const Component& component, int argc, char** argv, const std::function<int(Node&)>& body) {
  dds::set_log_component(component.name);
  CommandLine cli;
  bool help = false;
  const std::string error = parse(component, argc, argv, cli, help);
  if (help) {
    std::fputs(usage(component).c_str(), stdout);
    return kExitOk;
  }
  if (!error.empty()) {
    dds::log_error("%s", error.c_str());
    std::fputs(usage(component).c_str(), stderr);
    return kExitUsage;
  }
  // The launcher reads stdout and stderr through pipes. If it dies, a write to them must not
  // kill the process (SIGPIPE's default) before it has stopped cleanly (drives disabled, files
  // closed): the write fails with EPIPE and the line is lost, nothing else.
  std::signal(SIGPIPE, SIG_IGN);
  try {
    dds::install_signal_handlers();
  } catch (const std::exception& e) {
    dds::log_error("%s", e.what());
    return kExitFault;
  }
  DeployConfig deploy;
  RealtimeApplied realtime_applied;
  try {
    deploy = load_deploy_config(cli.deploy_file);
  } catch (const std::exception& e) {
    dds::log_error("%s", e.what());
    return kExitConfig;
  }

  if (deploy.timing == TimingMode::kLockstep && deploy.lockstep.priority > 0) {
    // Every process of a lockstep run, the recorder included (deploy_config.hpp says why);
    // before Fast DDS's threads exist, so that they inherit it.
    std::string why;
    if (set_fifo_priority(deploy.lockstep.priority, &why)) {
      realtime_applied.fifo_priority = deploy.lockstep.priority;
      dds::log_info("lockstep: SCHED_FIFO priority %d", deploy.lockstep.priority);
    } else {
      dds::log_warn("lockstep: no SCHED_FIFO priority (needs root or CAP_SYS_NICE): %s",
                    why.c_str());
    }
  }
  if (component.realtime_priority && deploy.timing == TimingMode::kRealtime) {
    // Before Fast DDS's threads exist, so that they inherit the policy (the signal watcher,
    // started above, does not: it only turns a signal into a stop request).
    const RealtimeConfig& rt = deploy.realtime;
    std::string why;
    if (rt.priority == 0) {
      dds::log_warn("realtime.priority: 0 in %s: normal scheduling", deploy.source.c_str());
    } else if (set_fifo_priority(rt.priority, &why)) {
      realtime_applied.fifo_priority = rt.priority;
      dds::log_info("realtime: SCHED_FIFO priority %d", rt.priority);
    } else {
      dds::log_warn("realtime: no SCHED_FIFO priority (needs root or CAP_SYS_NICE): %s",
                    why.c_str());
    }
    // Memory locked: no page of the loop may be paged out and fault in (a major fault stalled
    // the plant for 98 ms on a machine under memory pressure).
    if (!rt.lock_memory) {
      dds::log_warn("realtime.lock_memory: false in %s: a paged-out page can stall the loop",
                    deploy.source.c_str());
    } else if (lock_touched_memory(&why)) {
      realtime_applied.memory_locked = true;
      dds::log_info("realtime: memory locked as it is touched");
    } else {
      dds::log_warn("realtime: memory not locked: %s", why.c_str());
    }
    // The CPU list, for every thread: the loop runs in Fast DDS's receive threads (SampleRelay)
    // or, in the plant, on this one; threads made from here on inherit it.
    const std::vector<int>& cpus = deploy.realtime.loop_cpus(component.name);
    if (!cpus.empty()) {
      try {
        pin_this_thread(cpus);
      } catch (const std::exception& e) {
        dds::log_error("%s: realtime cpus: %s", deploy.source.c_str(), e.what());
        return kExitConfig;
      }
      dds::log_info("realtime: on CPUs %s", cpu_list_json(cpus).c_str());
    }
    realtime_applied.loop_cpus = this_thread_cpus();
  }
  auto node = std::make_unique<Node>(component, std::move(cli), std::move(deploy));
  node->realtime_applied_ = realtime_applied;
  int code = kExitOk;
  try {
    code = body(*node);
  } catch (const StopDuringStartup&) {
    dds::log_info("stopped during start-up");
    code = kExitOk;
  } catch (const Fault& e) {
    node->fault(e.what());
    code = kExitFault;
  } catch (const std::exception& e) {
    if (node->configured_) {
      node->fault(e.what());
      code = kExitFault;
    } else {
      dds::log_error("%s", e.what());
      code = kExitConfig;
    }
  }
  try {
    node->write_stats(code);
  } catch (const std::exception& e) {
    dds::log_error("%s", e.what());
    if (code == kExitOk) code = kExitFault;
  }
  node.reset();
  return code;
}

// ---------------------------------------------------------------------------------------------

Node::Node(const Component& component, CommandLine command_line, DeployConfig deploy)
    : component_(component), command_line_(std::move(command_line)), deploy_(std::move(deploy)) {}

Node::~Node() {
  if (watcher_.joinable()) {
    watching_.store(false);
    watcher_.join();
  }
  status_reader_.reset();
  status_.reset();  // publishes STOPPED unless FAULT or STOPPED already
  participant_.reset();
}

std::chrono::nanoseconds Node::sample_period() const noexcept {
  return std::chrono::nanoseconds(static_cast<std::int64_t>(deploy_.Ts * 1e9 + 0.5));
}

std::chrono::nanoseconds Node::command_timeout() const noexcept {
  return std::chrono::nanoseconds(static_cast<std::int64_t>(deploy_.command_timeout * 1e9 + 0.5));
}

const std::string& Node::config_file(const std::string& deploy_entry) const noexcept {
  return command_line_.config_file.empty() ? deploy_entry : command_line_.config_file;
}

std::uint32_t Node::domain() const noexcept {
  return command_line_.domain ? *command_line_.domain
                              : static_cast<std::uint32_t>(deploy_.domain_id);
}

// --- Start-up --------------------------------------------------------------------------------

void Node::start_dds() {
  dds::ParticipantOptions options;
  options.domain_id = domain();
  options.qos_file = deploy_.qos_profiles;
  options.transport = dds::parse_transport(deploy_.transport);
  options.name = component_.name;
  // UDP interfaces: shm keeps UDP on loopback (ParticipantOptions' default: one host); udp is for
  // several hosts, so every interface until the deploy file can name them (dds.interfaces, to
  // come: then options.interfaces = deploy_.interfaces).
  if (options.transport == dds::Transport::kUdp) options.interfaces.clear();
  if (deploy_.security.enabled) {
    if (deploy_.security.dir.empty()) {
      throw ConfigError(deploy_.source +
                        ": security.dir: missing: DDS Security is on by default and needs the "
                        "directory deploy/security/make_security fills (e.g. security: {dir: "
                        "../build/security}); `security: {enabled: false}` turns it off");
    }
    options.security = dds::security_files(deploy_.security.dir, component_.name);
    try {
      dds::check_security_files(*options.security);
    } catch (const std::exception& e) {
      throw ConfigError(deploy_.source + ": security.dir: " + e.what());
    }
  } else {
    dds::log_warn(
        "DDS Security is OFF (%s: security.enabled: false): any participant on domain "
        "%u can read every topic and command the robot",
        deploy_.source.c_str(), options.domain_id);
  }
  if (deploy_.discovery == "server") {
    options.discovery = dds::ParticipantOptions::Discovery::kServer;
    options.discovery_server = deploy_.discovery_server;
  } else if (deploy_.discovery == "peers") {
    options.discovery = dds::ParticipantOptions::Discovery::kPeers;
    options.discovery_peers = deploy_.discovery_peers;
  }
  try {
    participant_ = std::make_unique<dds::Participant>(options);
  } catch (const std::exception& e) {
    throw ConfigError(deploy_.source +
                      (options.security ? ": dds / security.dir: " : ": dds.qos_profiles: ") +
                      e.what());
  }
  status_ = std::make_unique<dds::StatusPublisher>(*participant_, component_.name);
  notify_own();
  std::vector<std::string> peers;
  for (const char* name : kComponents) {
    if (std::string_view(name) != component_.name) peers.emplace_back(name);
  }
  status_reader_ = std::make_unique<dds::StatusReaders>(*participant_, peers);
  startup_deadline_ = Clock::now() + kStartupTimeout;
  watching_.store(true);
  watcher_ = std::thread([this] { watch_status(); });
  dds::log_info("domain %u, %s transport, %s, DDS Security %s, waiting for peers",
                options.domain_id, deploy_.transport.c_str(), to_string(deploy_.timing),
                options.security ? "on" : "OFF");
}

dds::Participant& Node::participant() {
  if (!participant_) throw std::logic_error("node: start_dds() first");
  return *participant_;
}

dds::StatusPublisher& Node::status() {
  if (!status_) throw std::logic_error("node: start_dds() first");
  return *status_;
}

std::chrono::milliseconds Node::startup_left() const {
  const auto left =
      std::chrono::duration_cast<std::chrono::milliseconds>(startup_deadline_ - Clock::now());
  return std::max(left, std::chrono::milliseconds(0));
}

void Node::check_authentication() const {
  static const std::vector<std::string> components(kComponents.begin(), kComponents.end());
  const std::vector<std::string> stalled =
      participant_->unauthenticated_peers(components, kAuthenticationTimeout);
  if (stalled.empty()) return;
  std::string list;
  for (const std::string& name : stalled) list += (list.empty() ? "" : ", ") + name;
  throw Fault("start-up: DDS Security authentication handshake stalled with " + list +
              " (discovered, not authenticated within " +
              std::to_string(kAuthenticationTimeout.count()) + " s)");
}

void Node::wait_for_peers_impl(const char* topic, std::size_t count,
                               const std::function<bool(std::chrono::milliseconds)>& wait) {
  // In slices, so that a stalled authentication handshake is seen within seconds.
  for (;;) {
    const auto left = startup_left();
    if (wait(std::min(left, std::chrono::milliseconds(500)))) return;
    if (dds::stop_requested() || left.count() == 0) break;
    check_authentication();
  }
  if (dds::stop_requested()) throw StopDuringStartup{};
  throw Fault("start-up timeout: " + std::string(topic) + " has not matched " +
              std::to_string(count) + " peer(s) within " + std::to_string(kStartupTimeout.count()) +
              " s");
}

void Node::ready() {
  status().set_state(STATE_READY);
  configured_ = true;
  notify_own();
  dds::log_info("ready");
}

void Node::running() {
  if (running_) return;
  running_ = true;
  status().set_state(STATE_RUNNING);
  notify_own();
}

void Node::fault(const std::string& reason) {
  dds::log_error("%s", reason.c_str());
  if (!status_) return;
  {
    std::lock_guard<std::mutex> lock(own_mutex_);
    own_fault_ = reason.substr(0, 128);
  }
  status_->set_fault(reason);
  notify_own();
}

void Node::stopped() {
  status().set_state(STATE_STOPPED);
  notify_own();
  status_->writer().wait_for_acknowledgments(std::chrono::milliseconds(1000));
}

void Node::notify_own() {
  if (!on_status_change_ || !status_) return;
  StatusView v;
  {
    std::lock_guard<std::mutex> lock(own_mutex_);
    v.state = status_->state();
    if (own_notified_ && *own_notified_ == v.state) return;
    own_notified_ = v.state;
    if (v.state == STATE_FAULT) v.fault = own_fault_;
  }
  v.name = component_.name;
  v.samples = status_->samples();
  v.dropped = status_->dropped();
  v.deadline_misses = status_->deadline_misses();
  on_status_change_(v);
}

// --- pgpc/status -----------------------------------------------------------------------------

void Node::on_status_change(std::function<void(const StatusView&)> callback) {
  on_status_change_ = std::move(callback);
}

void Node::watch_status() {
  while (watching_.load()) {
    const dds::WaitResult r = status_reader_->wait(kPoll);
    // After a stop request every wait returns at once: keep taking, at a calm pace.
    if (r == dds::WaitResult::kStopped || r == dds::WaitResult::kError) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    take_statuses();
  }
}

void Node::take_statuses() {
  ComponentStatus message;
  while (status_reader_->take(message) == dds::TakeResult::kSample) {
    StatusView v = view_of(message);
    if (v.name == component_.name) continue;
    bool changed = false;
    bool clock_stopped_now = false;
    {
      std::lock_guard<std::mutex> lock(statuses_mutex_);
      auto found = statuses_.find(v.name);
      changed = found == statuses_.end() || found->second.state != v.state ||
                found->second.fault != v.fault;
      statuses_[v.name] = v;
      if (!is_clock_client(v.name)) {
        if (v.state == STATE_STOPPED && !clock_stopped_.load()) {
          clock_samples_.store(v.samples);
          clock_stopped_.store(true);
          clock_stopped_now = true;
        }
      }
    }
    statuses_changed_.notify_all();
    if (changed && on_status_change_) on_status_change_(v);
    if (clock_stopped_now) {
      dds::log_info("%s reported STOPPED", v.name.c_str());
      if (stop_with_clock_.load()) dds::request_stop();
    }
  }
}

void Node::wait_until_ready(const std::vector<std::string>& names) {
  std::unique_lock<std::mutex> lock(statuses_mutex_);
  const auto missing = [&] {
    std::string list;
    for (const std::string& name : names) {
      const auto found = statuses_.find(name);
      if (found == statuses_.end() ||
          (found->second.state != STATE_READY && found->second.state != STATE_RUNNING)) {
        list += (list.empty() ? "" : ", ") + name;
      }
    }
    return list;
  };
  for (;;) {
    const std::string list = missing();
    if (list.empty()) return;
    if (dds::stop_requested()) throw StopDuringStartup{};
    check_authentication();
    if (Clock::now() >= startup_deadline_) {
      throw Fault("start-up timeout: not READY on pgpc/status within " +
                  std::to_string(kStartupTimeout.count()) + " s: " + list);
    }
    statuses_changed_.wait_for(lock, kPoll);
  }
}

// --- The loop --------------------------------------------------------------------------------

void Node::throttled_warn(Throttle& throttle, const char* text) noexcept {
  const std::int64_t now = dds::monotonic_ns();
  std::int64_t last = throttle.last_ns.load();
  if ((last != 0 && now - last < 1000000000) ||
      !throttle.last_ns.compare_exchange_strong(last, now)) {
    throttle.skipped.fetch_add(1);
    return;
  }
  const std::uint64_t skipped = throttle.skipped.exchange(0);
  if (skipped > 0) {
    dds::log_warn("%s (and %llu more like it in the last second)", text,
                  static_cast<unsigned long long>(skipped));
  } else {
    dds::log_warn("%s", text);
  }
}

void Node::drop(const char* format, ...) noexcept {
  if (status_) status_->count_dropped();
  char text[512];
  std::size_t used = static_cast<std::size_t>(std::snprintf(text, sizeof text, "dropped: "));
  std::va_list args;
  va_start(args, format);
  std::vsnprintf(text + used, sizeof text - used, format, args);
  va_end(args);
  throttled_warn(drop_throttle_, text);
}

void Node::warn_throttled(const char* format, ...) noexcept {
  char text[512];
  std::va_list args;
  va_start(args, format);
  std::vsnprintf(text, sizeof text, format, args);
  va_end(args);
  throttled_warn(warn_throttle_, text);
}

void Node::publish_failed(const char* topic, const char* why) noexcept {
  char text[256];
  std::snprintf(text, sizeof text, "could not write on %s: %s", topic, why);
  throttled_warn(publish_throttle_, text);
}

bool Node::publish_retry(const std::function<bool()>& write, const char* topic) {
  if (!lockstep()) {
    publish_failed(topic, "refused by Fast DDS");
    return false;
  }
  // Lockstep KEEP_ALL: write() waited max_blocking_time for a reader to take; try again.
  const auto deadline = Clock::now() + kLockstepTimeout;
  while (!dds::stop_requested()) {
    if (write()) return true;
    if (Clock::now() >= deadline) {
      throw Fault(std::string("lockstep: ") + topic + " stayed full for " +
                  std::to_string(kLockstepTimeout.count()) + " s (a reader stopped taking)");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return false;
}

void Node::check_peer(std::size_t matched, const char* topic) {
  if (matched > 0 || clock_stopped()) {
    peer_lost_since_ns_ = 0;
    return;
  }
  const std::int64_t now = dds::monotonic_ns();
  if (peer_lost_since_ns_ == 0) {
    peer_lost_since_ns_ = now;
    return;
  }
  if (now - peer_lost_since_ns_ >
      std::chrono::duration_cast<std::chrono::nanoseconds>(kPeerLostGrace).count()) {
    throw Fault(std::string("peer lost: no writer on ") + topic);
  }
}

// --- Stats -----------------------------------------------------------------------------------

void Node::stat(const std::string& key, double value) { stats_.add(key, value); }

void Node::stat(const std::string& key, const Percentiles& p) { stats_.add(key, p); }

void Node::write_stats(int exit_code) const {
  if (command_line_.out_dir.empty()) return;
  std::filesystem::create_directories(command_line_.out_dir);
  const std::string path = command_line_.out_dir + "/" + component_.name + ".json";
  const ComponentState state = status_ ? status_->state() : STATE_STOPPED;
  std::string fault;
  {
    std::lock_guard<std::mutex> lock(own_mutex_);
    if (state == STATE_FAULT) fault = own_fault_;
  }
  const auto count = [](std::uint64_t n) { return std::to_string(n); };
  StatsJson out;
  out.add_string("name", component_.name);
  out.add_json("exit_code", std::to_string(exit_code));
  out.add_string("state", state == STATE_FAULT ? "FAULT" : "STOPPED");
  out.add_string("fault", fault);
  out.add_string("timing", to_string(deploy_.timing));
  out.add_json("samples", count(status_ ? status_->samples() : 0));
  out.add_json("dropped", count(status_ ? status_->dropped() : 0));
  out.add_json("deadline_misses", count(status_ ? status_->deadline_misses() : 0));
  out.append(stats_);
  if (component_.realtime_priority && deploy_.timing == TimingMode::kRealtime) {
    // What the realtime hygiene achieved (it may be refused without root), and the memory the
    // process then holds: the resident set is what the lock on fault pins.
    const MemoryFigures memory = memory_figures();
    out.add_json(
        "realtime",
        "{\"fifo_priority\": " + std::to_string(realtime_applied_.fifo_priority) +
            ", \"memory_locked\": " + (realtime_applied_.memory_locked ? "true" : "false") +
            ", \"loop_cpus\": " + cpu_list_json(realtime_applied_.loop_cpus) +
            ", \"vm_rss_kb\": " + std::to_string(memory.vm_rss_kb) +
            ", \"vm_lck_kb\": " + std::to_string(memory.vm_lck_kb) + "}");
  }
  if (deploy_.timing == TimingMode::kLockstep) {
    out.add_json("lockstep",
                 "{\"fifo_priority\": " + std::to_string(realtime_applied_.fifo_priority) + "}");
  }
  if (pgpc_loop_allocations != nullptr) {
    // The allocation-counting build (run/loop_pass.hpp): allocations in the loop passes after
    // each thread's warm-up, the project's own and Fast DDS's.
    unsigned long long own = 0;
    unsigned long long fastdds = 0;
    pgpc_loop_allocations(&own, &fastdds);
    out.add_json("loop_allocations",
                 "{\"own\": " + std::to_string(own) + ", \"fastdds\": " + std::to_string(fastdds) +
                     ", \"warm_up_passes_per_thread\": " + std::to_string(kLoopWarmUpPasses) + "}");
  }
  if (status_reader_) out.add_json("status_impostors", count(status_reader_->impostors()));
  if (participant_) {
    // The UDP datagrams the RTPS validator passed on and dropped (by reason, the non-zero ones).
    const dds::RtpsCounts rtps = participant_->rtps_counts();
    std::string by_reason;
    for (std::size_t i = 1; i < dds::kRtpsVerdictCount; ++i) {
      if (rtps.by_verdict[i] == 0) continue;
      by_reason += (by_reason.empty() ? "" : ", ") +
                   json_string(dds::to_string(static_cast<dds::RtpsVerdict>(i))) + ": " +
                   count(rtps.by_verdict[i]);
    }
    out.add_json("rtps_datagrams", "{\"accepted\": " + count(rtps.accepted()) +
                                       ", \"dropped\": " + count(rtps.dropped()) +
                                       ", \"dropped_by_reason\": {" + by_reason + "}}");
  }
  if (deploy_.security.enabled) {
    // The session keys the crypto plugin derived once per key (dds/crypto_cache.hpp).
    const dds::CryptoCacheCounts crypto = dds::crypto_cache_counts();
    const auto flag = [](bool on) { return on ? "true" : "false"; };
    out.add_json("crypto_cache", std::string("{\"active\": ") + flag(crypto.active) +
                                     ", \"exported\": " + flag(crypto.exported) + ", \"hits\": " +
                                     count(crypto.hits) + ", \"misses\": " + count(crypto.misses) +
                                     ", \"evictions\": " + count(crypto.evictions) +
                                     ", \"copied_inits\": " + count(crypto.copied_inits) + "}");
  }
  out.write(path);
}

// --- SampleRelay ------------------------------------------------------------------------

SampleRelay::~SampleRelay() {
  for (const auto& detach : detach_) detach();
}

// Fast DDS calls a listener with its reader's lock held, and `work` takes from every attached
// reader: a callback that waited for mutex_ could deadlock with one that holds it (a reader's
// lock against mutex_, seen with UDP's several receive threads). So a callback only tries the
// lock; the thread that holds it runs `work` again for the callbacks it turned away (dirty_).
void SampleRelay::on_data() noexcept {
  dirty_.store(true);
  while (dirty_.load() && mutex_.try_lock()) {
    drain();
    mutex_.unlock();
  }
}

void SampleRelay::drain() noexcept {
  while (dirty_.exchange(false)) {
    if (handed_ || finished_ || failure_) continue;  // serve() runs `work` after publishing
    try {
      const LoopPass pass;
      if (!work_()) {
        handed_ = true;
        wake_.notify_one();
      }
    } catch (...) {
      failure_ = std::current_exception();
      dds::request_stop();
      wake_.notify_one();
    }
  }
}

void SampleRelay::finish() noexcept {
  finished_ = true;
  wake_.notify_one();
}

void SampleRelay::serve(const std::function<void()>& publish, const std::function<void()>& idle) {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    drain();
    if (dds::stop_requested() || finished_ || failure_) break;
    if (!wake_.wait_for(lock, kPoll, [this] { return handed_ || finished_ || failure_; })) {
      drain();
      idle();  // under the lock: it may look at what `work` keeps
      continue;
    }
    if (!handed_) continue;
    lock.unlock();  // callbacks do nothing while handed_: the receive thread stays free
    publish();
    lock.lock();
    handed_ = false;
    dirty_.store(true);  // what came meanwhile
  }
  if (failure_) std::rethrow_exception(failure_);
}

}  // namespace pgpc::node
