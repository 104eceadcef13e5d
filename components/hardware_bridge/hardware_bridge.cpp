// hardware_bridge: the robot's drives (or the drive_emulator standing in for them) as a DDS
// process. Same topics as plant_simulator; it owns the sample clock and talks to the drives over
// the drive protocol (components/drive_protocol/README.md), one target frame per sample.
//
// Ports:
//   out  pgpc/drive_state    DriveState       sample k at t_k: q1 [rad], dq1 [rad/s] (m each, the
//                                             encoders at the joint, from the last actual frame),
//                                             true_pose EMPTY (no one knows it on hardware), valid
//                                             = the frame is fresh and every drive is enabled
//   in   pgpc/drive_command  DriveCommand     torques [N m] (m) for [k, k+1]; applied to k only
//   in   pgpc/status         ComponentStatus  start condition: every node::kClockClients READY
//   out  pgpc/status         ComponentStatus  RUNNING, STOPPED after sample K-1, or FAULT
//
// Realtime only (a lockstep deploy file is a bad config, exit 3): the drives run in wall time.
// Start-up (before any DDS traffic): identity request; the reply must match the robot
// description (drive count, every gear ratio and torque limit, Ts) else exit 3 naming what
// differs; a drive in fault (or with a latched fault code) at start: exit 1 (the operator resets
// it). After every client is READY: shutdown, then enable operation on every drive (timeout:
// exit 1), then the cyclic exchange:
//   t_k: publish DriveState k (from the actual frame answering target k-1);
//   until t_k + 0.8 Ts: wait for DriveCommand k (late: hold the last one, deadline miss;
//   stale/invalid: dropped, counted); clamp to the torque limits (counted); send target k;
//   until t_k+1: receive the actual frame answering k (bad CRC, out of sequence, wrong
//   sample: dropped, counted by the protocol library's verdicts).
// Safe state: the first command without usable control (allocation_status kAllocationSkipped:
// e.g. the controller's following-error fault) -> quick stop on every drive to the end of the
// run, FAULT naming the sample, exit 1 at the end.
// Watchdogs: no valid command for command_timeout -> quick stop on every drive, FAULT, the link
// keeps running (drives stay in quick stop), exit 1 at the end. No valid actual frame for
// link_timeout -> FAULT, DriveState valid = false from then on, exit 1 at the end. A drive that
// reports a fault (or leaves operation-enabled) -> FAULT naming the drive (0-based, as the
// emulator's config counts) and its code (hex), quick stop on every drive, the run stops, exit 1.
// Any stop (end of run, fault, SIGINT/SIGTERM): shutdown, then disable voltage, before exiting.
// Stats (--out DIR/hardware_bridge.json): frames sent/received/dropped by reason, deadline
// misses, stale/invalid commands, torque clamps, the watchdogs, the drives' final states.
//
//   hardware_bridge --deploy FILE [--config FILE] [--domain N] [--out DIR]

#include <time.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include "config/config_node.hpp"
#include "dds/node.hpp"
#include "dds/node_message.hpp"
#include "drive_protocol/drive_state_machine.hpp"
#include "drive_protocol/fault_codes.hpp"
#include "drive_protocol/frames.hpp"
#include "drive_protocol/sequence.hpp"
#include "drive_protocol/udp_socket.hpp"
#include "loop_setup.hpp"

namespace pgpc {
namespace {

namespace dp = drive_protocol;
using dds::TakeResult;
using dds::WaitResult;
using ull = unsigned long long;

constexpr const char* kName = "hardware_bridge";
/// The command for sample k is awaited until t_k + this x Ts, so that the drives' answer is
/// back before t_k+1 (on loopback the round trip takes tens of microseconds).
constexpr double kCommandWindow = 0.8;

/// config/hardware/bridge.yaml.
struct BridgeConfig {
  std::string source = "<built-in bridge defaults>";
  std::string drives = "127.0.0.1:47402";  ///< the drive controller's UDP endpoint
  std::string local = "0.0.0.0:0";         ///< the bridge's own endpoint (port 0: any)
  double link_timeout = 0.05;              ///< [s] no valid actual frame -> FAULT
  double handshake_timeout = 2.0;          ///< [s] identity reply, enabling
  int max_consecutive_link_errors = 10;    ///< invalid datagrams in a row -> FAULT; 0 off
  double ratio_tolerance = 1e-9;           ///< relative, gear ratio / torque limit / Ts
};

BridgeConfig load_bridge_config(const std::string& file) {
  const ConfigNode root = ConfigNode::load_file(file);
  BridgeConfig c;
  c.source = file;
  c.drives = root.text("drives", c.drives);
  c.local = root.text("local", c.local);
  dp::Endpoint e;
  if (!dp::parse_endpoint(c.drives, e)) root.fail("drives", "expected ADDR:PORT (IPv4)");
  if (!dp::parse_endpoint(c.local, e)) root.fail("local", "expected ADDR:PORT (IPv4)");
  c.link_timeout = root.positive("link_timeout", c.link_timeout);
  c.handshake_timeout = root.positive("handshake_timeout", c.handshake_timeout);
  c.max_consecutive_link_errors =
      root.integer("max_consecutive_link_errors", c.max_consecutive_link_errors);
  if (c.max_consecutive_link_errors < 0) root.fail("max_consecutive_link_errors", "must be >= 0");
  c.ratio_tolerance = root.positive("ratio_tolerance", c.ratio_tolerance);
  root.finish();
  return c;
}

bool sleep_until(std::int64_t t_ns) noexcept {
  timespec t{};
  t.tv_sec = static_cast<time_t>(t_ns / 1000000000);
  t.tv_nsec = static_cast<long>(t_ns % 1000000000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) == EINTR) {
    if (dds::stop_requested()) return false;
  }
  return !dds::stop_requested();
}

bool differs(double a, double b, double tolerance) noexcept {
  return std::abs(a - b) > tolerance * std::max({1.0, std::abs(a), std::abs(b)});
}

std::string hex(std::uint16_t code) {
  char text[16];
  std::snprintf(text, sizeof text, "0x%04X", static_cast<unsigned>(code));
  return text;
}

class BridgeProcess {
 public:
  explicit BridgeProcess(node::Node& node)
      : node_(node), setup_(load_loop_setup(node.deploy().source)) {
    if (node_.lockstep()) {
      throw ConfigError(setup_.deploy.source +
                        ": timing: lockstep: the hardware bridge runs the real drives in real "
                        "time only (set timing: realtime)");
    }
    config_ = load_bridge_config(node_.config_file(setup_.deploy.plant));
    const RobotDescription& robot = setup_.model->description();
    m_ = setup_.model->arm_count();
    K_ = static_cast<std::uint64_t>(setup_.trajectory->sample_count());
    for (int i = 0; i < m_; ++i) limit_[static_cast<std::size_t>(i)] =
        robot.arms[static_cast<std::size_t>(i)].torque_limit;
    dp::parse_endpoint(config_.drives, drives_);
    dp::Endpoint local;
    dp::parse_endpoint(config_.local, local);
    try {
      link_.open(local);
    } catch (const std::system_error& e) {
      throw node::Fault(std::string("link: ") + e.what());
    }
    q1_.assign(static_cast<std::size_t>(m_), 0.0);
    dq1_.assign(static_cast<std::size_t>(m_), 0.0);
    torque_.fill(0.0);
    handshake(robot);
  }

  int run() {
    node_.start_dds();
    states_.emplace(node_.participant(), dds::TopicTraits<DriveState>::kWriterProfile);
    commands_.emplace(node_.participant());
    node_.wait_for_peers(*states_, 3);
    node_.wait_for_peers(*commands_, 1);
    node_.ready();
    node_.wait_until_ready({node::kClockClients.begin(), node::kClockClients.end()});
    bool completed = false;
    try {
      enable();
      node_.running();
      dds::log_info("realtime: %llu samples, Ts = %g s, drives at %s", static_cast<ull>(K_),
                    setup_.deploy.Ts, config_.drives.c_str());
      completed = run_realtime();
    } catch (...) {
      disable();
      report();
      throw;
    }
    node_.flush(*states_);
    disable();
    report();
    if (failed_) {
      // Last log line (the launcher quotes it): why the run failed.
      dds::log_error("run failed: %s", first_fault_.c_str());
      return node::kExitFault;  // FAULT stays on pgpc/status
    }
    if (completed) node_.stopped();
    return node::kExitOk;
  }

 private:
  // --- The link ---------------------------------------------------------------------------

  void send_target(std::uint64_t k, std::uint16_t controlword, bool with_torque) noexcept {
    dp::TargetFrame f;
    f.sequence = tx_sequence_.next();
    f.sample = k;
    f.drive_count = m_;
    for (int i = 0; i < m_; ++i) {
      const auto u = static_cast<std::size_t>(i);
      f.drives[u].controlword = controlword;
      f.drives[u].torque = with_torque ? torque_[u] : 0.0;
    }
    const std::size_t n = dp::encode(f, tx_.data(), tx_.size());
    if (link_.send_to(drives_, tx_.data(), n) == dp::SocketStatus::kOk) {
      ++frames_sent_;
    } else {
      ++send_errors_;
    }
  }

  /// Receives datagrams until the actual frame answering sample k arrives (true) or the
  /// absolute time `until` passes (false). Everything else is dropped and counted.
  bool receive_actual(std::uint64_t k, std::int64_t until) noexcept {
    for (;;) {
      const std::int64_t left = until - dds::monotonic_ns();
      if (left <= 0) return false;
      std::size_t size = 0;
      dp::Endpoint from;
      const dp::SocketStatus s =
          link_.receive(rx_.data(), rx_.size(), size, from, std::chrono::nanoseconds(left));
      if (s == dp::SocketStatus::kTimeout) return false;
      if (s == dp::SocketStatus::kInterrupted) {
        if (dds::stop_requested()) return false;
        continue;
      }
      if (s != dp::SocketStatus::kOk) {
        ++receive_errors_;
        continue;
      }
      ++datagrams_;
      if (from != drives_) {
        ++drop_foreign_;
        continue;
      }
      const dp::DecodeStatus d = dp::decode(rx_.data(), size, actual_);
      if (d != dp::DecodeStatus::kOk) {
        if (d == dp::DecodeStatus::kBadCrc) ++drop_crc_; else ++drop_invalid_;
        ++consecutive_errors_;
        continue;
      }
      consecutive_errors_ = 0;
      if (actual_.drive_count != m_) {
        ++drop_invalid_;
        continue;
      }
      const dp::SequenceVerdict v = rx_sequence_.check(actual_.sequence);
      if (!dp::accepted(v)) {
        if (v == dp::SequenceVerdict::kDuplicate) ++drop_duplicate_; else ++drop_out_of_sequence_;
        continue;
      }
      if (actual_.sample != k) {
        ++drop_late_;  // answers an older target frame: never taken for this sample's
        continue;
      }
      ++frames_received_;
      last_actual_ns_ = dds::monotonic_ns();
      for (int i = 0; i < m_; ++i) {
        const auto u = static_cast<std::size_t>(i);
        q1_[u] = actual_.drives[u].position;
        dq1_[u] = actual_.drives[u].velocity;
        drive_state_[u] = actual_.drives[u].state;
        drive_code_[u] = actual_.drives[u].fault_code;
      }
      return true;
    }
  }

  /// One exchange outside the cycle (start-up, stop): send, wait up to `timeout` for the answer.
  bool exchange(std::uint16_t controlword, std::int64_t timeout_ns) {
    const std::uint64_t k = aux_sample_++;
    send_target(k, controlword, false);
    return receive_actual(k, dds::monotonic_ns() + timeout_ns);
  }

  void handshake(const RobotDescription& robot) {
    const std::int64_t deadline =
        dds::monotonic_ns() + static_cast<std::int64_t>(config_.handshake_timeout * 1e9);
    dp::IdentityReply reply;
    bool got = false;
    while (!got && dds::monotonic_ns() < deadline) {
      if (dds::stop_requested()) throw node::Fault("stopped during the handshake");
      const std::uint32_t seq = tx_sequence_.next();
      const std::size_t n = dp::encode(dp::IdentityRequest{seq}, tx_.data(), tx_.size());
      link_.send_to(drives_, tx_.data(), n);
      const std::int64_t until = std::min(deadline, dds::monotonic_ns() + 100000000);
      while (!got) {
        const std::int64_t left = until - dds::monotonic_ns();
        if (left <= 0) break;
        std::size_t size = 0;
        dp::Endpoint from;
        if (link_.receive(rx_.data(), rx_.size(), size, from, std::chrono::nanoseconds(left)) !=
            dp::SocketStatus::kOk) {
          continue;
        }
        got = from == drives_ && dp::decode(rx_.data(), size, reply) == dp::DecodeStatus::kOk &&
              reply.sequence == seq;
      }
    }
    if (!got) {
      throw node::Fault("handshake: no identity reply from the drives at " + config_.drives +
                        " within " + std::to_string(config_.handshake_timeout) + " s (" +
                        config_.source + ": drives)");
    }
    std::string name(reply.robot_name.data());
    dds::log_info("drives at %s: %s v%u.%u.%u, %d drives, Ts %g s, watchdog %g s",
                  config_.drives.c_str(), name.c_str(), reply.version_major,
                  reply.version_minor, reply.version_patch, reply.drive_count,
                  reply.sample_time, reply.watchdog_timeout);
    const std::string against = " (robot description " + setup_.deploy.robot + ")";
    if (reply.drive_count != m_) {
      throw ConfigError("handshake: drive count differs: the drives report " +
                        std::to_string(reply.drive_count) + ", the robot has " +
                        std::to_string(m_) + against);
    }
    const double tol = config_.ratio_tolerance;
    for (int i = 0; i < m_; ++i) {
      const auto u = static_cast<std::size_t>(i);
      const dp::DriveIdentity& d = reply.drives[u];
      char text[256];
      if (differs(d.gear_ratio, robot.arms[u].gear_ratio, tol)) {
        std::snprintf(text, sizeof text,
                      "handshake: gear ratio of drive %d (0-based) differs: the drives report "
                      "%g, the robot has %g",
                      i, d.gear_ratio, robot.arms[u].gear_ratio);
        throw ConfigError(text + against);
      }
      if (differs(d.torque_limit, robot.arms[u].torque_limit, tol)) {
        std::snprintf(text, sizeof text,
                      "handshake: torque limit of drive %d (0-based) differs: the drives report "
                      "%g N m, the robot has %g N m",
                      i, d.torque_limit, robot.arms[u].torque_limit);
        throw ConfigError(text + against);
      }
    }
    if (differs(reply.sample_time, setup_.deploy.Ts, tol)) {
      throw ConfigError("handshake: sample time differs: the drives run Ts = " +
                        std::to_string(reply.sample_time) + " s, the deploy file has " +
                        std::to_string(setup_.deploy.Ts) + " s (" + setup_.deploy.source + ")");
    }
    // The drives' state: one exchange with "shutdown" (no torque, no watchdog armed).
    bool answered = false;
    for (int attempt = 0; attempt < 5 && !answered; ++attempt) {
      answered = exchange(dp::controlword::kShutdown, 100000000);
    }
    if (!answered) {
      throw node::Fault("handshake: the drives did not answer 5 target frames (0.1 s each)");
    }
    for (int i = 0; i < m_; ++i) {
      const auto u = static_cast<std::size_t>(i);
      if (drive_state_[u] == dp::DriveState::kFault || drive_code_[u] != dp::FaultCode::kNone) {
        throw node::Fault("drive " + std::to_string(i) + " (0-based) reports " +
                          dp::to_string(drive_state_[u]) + " with fault code " +
                          hex(static_cast<std::uint16_t>(drive_code_[u])) + " (" +
                          dp::to_string(drive_code_[u]) +
                          ") at start: refusing to run; reset the drive first");
      }
    }
  }

  /// shutdown -> enable operation on every drive, frame by frame, within handshake_timeout.
  void enable() {
    const std::int64_t deadline =
        dds::monotonic_ns() + static_cast<std::int64_t>(config_.handshake_timeout * 1e9);
    const std::int64_t Ts = node_.sample_period().count();
    auto all = [this](dp::DriveState s) {
      for (int i = 0; i < m_; ++i) if (drive_state_[static_cast<std::size_t>(i)] != s) return false;
      return true;
    };
    while (!all(dp::DriveState::kOperationEnabled)) {
      if (dds::stop_requested()) throw node::Fault("stopped while enabling the drives");
      if (dds::monotonic_ns() > deadline) {
        std::string states;
        for (int i = 0; i < m_; ++i) {
          states += std::string(i ? ", " : "") + dp::to_string(drive_state_[static_cast<std::size_t>(i)]);
        }
        throw node::Fault("enable: the drives did not reach operation-enabled within " +
                          std::to_string(config_.handshake_timeout) + " s (states: " + states +
                          ")");
      }
      for (int i = 0; i < m_; ++i) {
        const auto u = static_cast<std::size_t>(i);
        if (drive_state_[u] == dp::DriveState::kFault) {
          throw node::Fault("enable: drive " + std::to_string(i) + " (0-based) in fault, code " +
                            hex(static_cast<std::uint16_t>(drive_code_[u])));
        }
      }
      const bool ready = all(dp::DriveState::kReadyToSwitchOn) ||
                         all(dp::DriveState::kOperationEnabled);
      exchange(ready ? dp::controlword::kEnableOperation : dp::controlword::kShutdown, Ts);
    }
    enabled_ = true;
  }

  /// Shutdown, then disable voltage (each answered, or 0.1 s).
  void disable() noexcept {
    if (!link_.is_open() || !enabled_) return;
    exchange(dp::controlword::kShutdown, 100000000);
    exchange(dp::controlword::kDisableVoltage, 100000000);
    for (int i = 0; i < m_; ++i) {
      dds::log_info("drive %d: %s, code %s at stop", i,
                    dp::to_string(drive_state_[static_cast<std::size_t>(i)]),
                    hex(static_cast<std::uint16_t>(drive_code_[static_cast<std::size_t>(i)]))
                        .c_str());
    }
    enabled_ = false;
  }

  // --- DDS ----------------------------------------------------------------------------------

  void publish_state(std::uint64_t k, bool fresh) {
    bool enabled = true;
    for (int i = 0; i < m_; ++i) {
      enabled = enabled && drive_state_[static_cast<std::size_t>(i)] == dp::DriveState::kOperationEnabled;
    }
    const bool valid = fresh && enabled && !link_lost_;
    if (!valid) ++invalid_states_;
    state_.sample(k);
    state_.q1() = q1_;
    state_.dq1() = dq1_;
    state_.true_pose().clear();
    state_.valid(valid);
    state_.stamp_ns(dds::monotonic_ns());
    node_.publish(*states_, state_);
    node_.status().count_sample(k);
  }

  bool take_command(std::uint64_t k, std::int64_t published_ns) {
    bool got = false;
    while (commands_->take(command_) == TakeResult::kSample) {
      const std::uint64_t j = command_.sample();
      if (!node::accept_command(node_, j, command_.torque(), k, m_, stale_, invalid_commands_)) {
        continue;
      }
      if (got) {  // the first valid command for k is applied, as in plant_simulator
        node_.drop("DriveCommand %llu: a second one for the sample (the first is applied)",
                   static_cast<unsigned long long>(j));
        continue;
      }
      const std::int64_t now = dds::monotonic_ns();
      latency_us_.push_back(static_cast<double>(now - published_ns) * 1e-3);
      last_command_ns_ = now;
      for (int i = 0; i < m_; ++i) {
        const auto u = static_cast<std::size_t>(i);
        const double t = command_.torque()[u];
        const double limited = std::clamp(t, -limit_[u], limit_[u]);
        if (limited != t) ++clamped_;
        torque_[u] = limited;
      }
      if (command_.allocation_status() == kAllocationSkipped && !safe_state_) {
        safe_state_ = true;
        failed_ = true;
        safe_state_sample_ = j;
        fault("safe state: no usable control in DriveCommand " + std::to_string(j) +
              " (allocation skipped): quick stop on every drive to the end of the run");
      }
      got = true;
    }
    return got;
  }

  bool run_realtime() {
    const std::int64_t Ts = node_.sample_period().count();
    const std::int64_t command_timeout = node_.command_timeout().count();
    const auto link_timeout = static_cast<std::int64_t>(config_.link_timeout * 1e9);
    const auto window = static_cast<std::int64_t>(kCommandWindow * static_cast<double>(Ts));
    // Sample 0 right away: the drives were enabled by the last exchange and their watchdog
    // (50 ms) runs from it.
    std::int64_t t0 = dds::monotonic_ns();
    last_command_ns_ = t0;
    last_actual_ns_ = t0;
    bool fresh = true;  // the enable exchange just answered
    for (std::uint64_t k = 0; k < K_; ++k) {
      std::int64_t t_k = t0 + static_cast<std::int64_t>(k) * Ts;
      if (!sleep_until(t_k)) return false;
      const std::int64_t woke = dds::monotonic_ns();
      if (woke - t_k > Ts) {
        // The bridge itself lost real time (the host stalled it): re-anchor, as the plant does,
        // and give the controller and the link a fresh window: their silence during our stall
        // is not their fault. (The drives' own watchdog may have tripped meanwhile: then the
        // next answer shows it, and the run stops on it.)
        ++overruns_;
        t0 += woke - t_k;
        t_k = woke;
        last_command_ns_ = std::max(last_command_ns_, woke);
        last_actual_ns_ = std::max(last_actual_ns_, woke);
      }
      // An answer that missed t_k (a late command, a busy host): a short grace before state k
      // goes out invalid. A still later one is dropped in the next receive (dropped_late).
      if (!fresh && k > 0) fresh = receive_actual(k - 1, dds::monotonic_ns() + Ts / 10);
      const std::int64_t published = t_k;
      publish_state(k, fresh);
      bool got = false;
      for (std::int64_t now = dds::monotonic_ns(); !got && now < t_k + window;
           now = dds::monotonic_ns()) {
        const WaitResult waited = commands_->wait(std::chrono::nanoseconds(t_k + window - now));
        if (waited == WaitResult::kStopped) return false;
        if (waited == WaitResult::kReady) got = take_command(k, published);
      }
      if (!got) node_.status().count_deadline_miss();  // the last command is held
      const std::int64_t now = dds::monotonic_ns();
      if (!command_watchdog_ && now - last_command_ns_ > command_timeout) {
        trip_command_watchdog(k, now - last_command_ns_);
      }
      const bool stop = command_watchdog_ || link_lost_ || safe_state_;
      send_target(k, stop ? dp::controlword::kQuickStop : dp::controlword::kEnableOperation,
                  !stop);
      fresh = receive_actual(k, t_k + Ts);
      if (!fresh) ++missing_actual_;  // (an answer caught in the grace above counts here too)
      if (!link_lost_ && dds::monotonic_ns() - last_actual_ns_ > link_timeout) {
        trip_link(k, "no valid actual frame for " +
                         std::to_string(static_cast<double>(dds::monotonic_ns() - last_actual_ns_) * 1e-9) +
                         " s (link_timeout " + std::to_string(config_.link_timeout) + " s)");
      }
      if (!link_lost_ && config_.max_consecutive_link_errors > 0 &&
          consecutive_errors_ >= config_.max_consecutive_link_errors) {
        trip_link(k, std::to_string(consecutive_errors_) + " invalid datagrams in a row");
      }
      if (fresh && !stop && check_drives(k)) {
        // A drive fault: quick stop on every drive, then the run stops.
        exchange(dp::controlword::kQuickStop, Ts);
        return false;
      }
    }
    return true;
  }

  /// True (FAULT published) if a drive reports a fault or left operation-enabled.
  bool check_drives(std::uint64_t k) {
    for (int i = 0; i < m_; ++i) {
      const auto u = static_cast<std::size_t>(i);
      if (drive_state_[u] == dp::DriveState::kOperationEnabled &&
          drive_code_[u] == dp::FaultCode::kNone) {
        continue;
      }
      const auto code = static_cast<std::uint16_t>(drive_code_[u]);
      const std::string reason = "drive " + std::to_string(i) + " (0-based) " +
                                 (drive_state_[u] == dp::DriveState::kFault ? "fault" : "stopped") +
                                 ": fault code " + hex(code) + " (" +
                                 dp::to_string(drive_code_[u]) + "), state " +
                                 dp::to_string(drive_state_[u]) + " at sample " +
                                 std::to_string(k) + ": quick stop on every drive";
      failed_ = true;
      drive_fault_ = true;
      drive_fault_index_ = i;
      drive_fault_code_ = code;
      drive_fault_sample_ = k;
      fault(reason);
      return true;
    }
    return false;
  }

  void trip_command_watchdog(std::uint64_t k, std::int64_t silent_ns) {
    command_watchdog_ = true;
    failed_ = true;
    watchdog_after_s_ = static_cast<double>(silent_ns) * 1e-9;
    watchdog_sample_ = k;
    watchdog_ns_ = dds::monotonic_ns();
    char reason[160];
    std::snprintf(reason, sizeof reason,
                  "watchdog: no valid drive command for %.3f s (command_timeout %.3f s): quick "
                  "stop on every drive from sample %llu",
                  watchdog_after_s_, setup_.deploy.command_timeout, static_cast<ull>(k));
    fault(reason);
  }

  void trip_link(std::uint64_t k, const std::string& why) {
    link_lost_ = true;
    failed_ = true;
    link_sample_ = k;
    fault("link: " + why + " at sample " + std::to_string(k) +
          ": DriveState invalid from here, quick stop on every drive");
  }

  void fault(const std::string& reason) {
    if (first_fault_.empty()) first_fault_ = reason;
    node_.fault(reason);
  }

  void report() {
    node_.stat("loop_latency", node::percentiles(latency_us_));
    node_.stat("commands", static_cast<double>(latency_us_.size()));
    node_.stat("stale_commands", static_cast<double>(stale_));
    node_.stat("invalid_commands", static_cast<double>(invalid_commands_));
    node_.stat("torque_clamped", static_cast<double>(clamped_));
    node_.stat("frames_sent", static_cast<double>(frames_sent_));
    node_.stat("send_errors", static_cast<double>(send_errors_));
    node_.stat("datagrams_received", static_cast<double>(datagrams_));
    node_.stat("actual_frames_accepted", static_cast<double>(frames_received_));
    node_.stat("actual_frames_missing", static_cast<double>(missing_actual_));
    node_.stat("dropped_crc", static_cast<double>(drop_crc_));
    node_.stat("dropped_invalid", static_cast<double>(drop_invalid_));
    node_.stat("dropped_duplicate", static_cast<double>(drop_duplicate_));
    node_.stat("dropped_out_of_sequence", static_cast<double>(drop_out_of_sequence_));
    node_.stat("dropped_late", static_cast<double>(drop_late_));
    node_.stat("dropped_foreign", static_cast<double>(drop_foreign_));
    node_.stat("sequence_gaps_lost", static_cast<double>(rx_sequence_.lost()));
    node_.stat("receive_errors", static_cast<double>(receive_errors_));
    node_.stat("invalid_states_published", static_cast<double>(invalid_states_));
    node_.stat("bridge_overruns", static_cast<double>(overruns_));
    node_.stat("safe_state", safe_state_ ? 1.0 : 0.0);
    if (safe_state_) node_.stat("safe_state_sample", static_cast<double>(safe_state_sample_));
    node_.stat("watchdog_tripped", command_watchdog_ ? 1.0 : 0.0);
    if (command_watchdog_) {
      node_.stat("watchdog_after_s", watchdog_after_s_);
      node_.stat("watchdog_sample", static_cast<double>(watchdog_sample_));
      node_.stat("watchdog_stamp_ns", static_cast<double>(watchdog_ns_));
    }
    node_.stat("link_lost", link_lost_ ? 1.0 : 0.0);
    if (link_lost_) node_.stat("link_lost_sample", static_cast<double>(link_sample_));
    node_.stat("drive_fault", drive_fault_ ? 1.0 : 0.0);
    if (drive_fault_) {
      node_.stat("drive_fault_drive", drive_fault_index_);
      node_.stat("drive_fault_code", drive_fault_code_);
      node_.stat("drive_fault_sample", static_cast<double>(drive_fault_sample_));
    }
    for (int i = 0; i < m_; ++i) {
      const auto u = static_cast<std::size_t>(i);
      node_.stat("final_state_drive_" + std::to_string(i), static_cast<double>(drive_state_[u]));
      node_.stat("final_code_drive_" + std::to_string(i), static_cast<double>(drive_code_[u]));
    }
  }

  node::Node& node_;
  LoopSetup setup_;
  BridgeConfig config_;
  int m_ = 0;
  std::uint64_t K_ = 0;
  std::array<double, dp::kMaxDrives> limit_{};
  std::array<double, dp::kMaxDrives> torque_{};

  dp::UdpSocket link_;
  dp::Endpoint drives_;
  dp::SequenceCounter tx_sequence_{1};
  dp::SequenceChecker rx_sequence_;
  std::array<std::uint8_t, dp::kMaxFrameSize> tx_{}, rx_{};
  dp::ActualFrame actual_;
  std::uint64_t aux_sample_ = 1u << 30;  // sample numbers of the exchanges outside the cycle
  std::array<dp::DriveState, dp::kMaxDrives> drive_state_{};
  std::array<dp::FaultCode, dp::kMaxDrives> drive_code_{};
  std::vector<double> q1_, dq1_;
  bool enabled_ = false;

  std::optional<dds::Writer<DriveState>> states_;
  std::optional<dds::Reader<DriveCommand>> commands_;
  DriveState state_ = dds::make_sample<DriveState>();
  DriveCommand command_ = dds::make_sample<DriveCommand>();

  std::vector<double> latency_us_;
  std::uint64_t stale_ = 0, invalid_commands_ = 0, clamped_ = 0;
  std::uint64_t frames_sent_ = 0, send_errors_ = 0, datagrams_ = 0, frames_received_ = 0;
  std::uint64_t missing_actual_ = 0, drop_crc_ = 0, drop_invalid_ = 0, drop_duplicate_ = 0;
  std::uint64_t drop_out_of_sequence_ = 0, drop_late_ = 0, drop_foreign_ = 0;
  std::uint64_t receive_errors_ = 0, invalid_states_ = 0, overruns_ = 0;
  int consecutive_errors_ = 0;
  std::int64_t last_command_ns_ = 0, last_actual_ns_ = 0;
  bool failed_ = false;
  std::string first_fault_;
  bool command_watchdog_ = false;
  bool safe_state_ = false;  // a command without usable control came: quick stop to the end
  std::uint64_t safe_state_sample_ = 0;
  double watchdog_after_s_ = 0.0;
  std::uint64_t watchdog_sample_ = 0;
  std::int64_t watchdog_ns_ = 0;
  bool link_lost_ = false;
  std::uint64_t link_sample_ = 0;
  bool drive_fault_ = false;
  int drive_fault_index_ = 0;
  std::uint16_t drive_fault_code_ = 0;
  std::uint64_t drive_fault_sample_ = 0;
};

}  // namespace
}  // namespace pgpc

int main(int argc, char** argv) {
  return pgpc::node::run(
      {pgpc::kName, "The robot's drives over the drive protocol (UDP), owner of the sample "
                    "clock: DriveCommand k in, DriveState k out."},
      argc, argv, [](pgpc::node::Node& node) { return pgpc::BridgeProcess(node).run(); });
}
