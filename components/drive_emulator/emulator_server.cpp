#include "emulator_server.hpp"

#include <time.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <limits>
#include <system_error>

#include "config/json_text.hpp"
#include "log.hpp"

namespace pgpc::emulator {

namespace dp = drive_protocol;

std::int64_t monotonic_ns() noexcept {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1000000000 + t.tv_nsec;
}

EmulatorServer::EmulatorServer(const EmulatorSetup& setup, const dp::Endpoint& listen) {
  emulator_.configure(setup);
  socket_.open(listen);
}

bool EmulatorServer::fail(const char* what, int error) {
  error_ = std::string(what) + ": " + std::system_category().message(error);
  return false;
}

void EmulatorServer::send(const dp::Endpoint& to, const std::uint8_t* data, std::size_t size) {
  const dp::SocketStatus s = socket_.send_to(to, data, size);
  if (s == dp::SocketStatus::kOk) {
    ++server_stats_.sent;
  } else if (s == dp::SocketStatus::kWouldBlock) {
    ++server_stats_.send_would_block;
  } else {
    // A send error on a datagram socket (e.g. EPERM from a firewall) loses this answer only.
    ++server_stats_.send_errors;
    log_line("send to %s failed: %s", to.to_string().c_str(),
             std::system_category().message(socket_.last_error()).c_str());
  }
}

void EmulatorServer::send_due(std::int64_t now_ns) {
  while (delayed_count_ > 0 && delayed_[delayed_head_].send_at_ns <= now_ns) {
    const Delayed& d = delayed_[delayed_head_];
    send(d.to, d.bytes.data(), d.size);
    delayed_head_ = (delayed_head_ + 1) % kMaxDelayedReplies;
    --delayed_count_;
  }
}

bool EmulatorServer::run(const std::atomic<bool>& stop) {
  const std::int64_t started = monotonic_ns();
  log_line("serving %d drives of %s on udp %s: plant %s (%s), Ts = %g s, watchdog %.0f ms",
           emulator_.drive_count(), emulator_.plant().model().description().name.c_str(),
           endpoint().to_string().c_str(), to_string(emulator_.plant().config().profile),
           emulator_.plant().config().source.c_str(), emulator_.plant().sample_time(),
           emulator_.watchdog_timeout() * 1e3);
  bool ok = true;
  while (!stop.load()) {
    std::int64_t now = monotonic_ns();
    send_due(now);
    std::int64_t wait = std::chrono::nanoseconds(kPollPeriod).count();
    const std::int64_t deadline = emulator_.watchdog_deadline_ns();
    if (deadline != std::numeric_limits<std::int64_t>::max()) {
      wait = std::min(wait, std::max<std::int64_t>(0, deadline - now + 1));  // just past it
    }
    if (delayed_count_ > 0) {
      wait = std::min(wait, std::max<std::int64_t>(0, delayed_[delayed_head_].send_at_ns - now));
    }
    std::size_t size = 0;
    dp::Endpoint from;
    const dp::SocketStatus s =
        socket_.receive(rx_.data(), rx_.size(), size, from, std::chrono::nanoseconds(wait));
    now = monotonic_ns();
    if (s == dp::SocketStatus::kOk) {
      const Outgoing out = emulator_.handle(rx_.data(), size, from, now, tx_.data(), tx_.size());
      const double us = static_cast<double>(monotonic_ns() - now) * 1e-3;
      server_stats_.handle_max_us = std::max(server_stats_.handle_max_us, us);
      handle_total_us_ += us;
      ++server_stats_.handled;
      if (out.size > 0) {
        if (out.send_at_ns <= now && delayed_count_ == 0) {
          send(out.to, tx_.data(), out.size);
        } else if (delayed_count_ < kMaxDelayedReplies) {
          Delayed& d = delayed_[(delayed_head_ + delayed_count_) % kMaxDelayedReplies];
          d.send_at_ns = out.send_at_ns;
          d.to = out.to;
          d.size = out.size;
          std::memcpy(d.bytes.data(), tx_.data(), out.size);
          ++delayed_count_;
        } else {
          ++server_stats_.delay_queue_full;
        }
      }
    } else if (s == dp::SocketStatus::kTruncated) {
      emulator_.count_oversize();
    } else if (s == dp::SocketStatus::kError) {
      ok = fail("receive", socket_.last_error());
      break;
    }
    emulator_.tick(monotonic_ns());
  }
  server_stats_.run_seconds = static_cast<double>(monotonic_ns() - started) * 1e-9;
  server_stats_.handle_mean_us = server_stats_.handled > 0
                                     ? handle_total_us_ / static_cast<double>(server_stats_.handled)
                                     : 0.0;
  return ok;
}

void EmulatorServer::write_stats(const std::string& file) const {
  const EmulatorStats& e = emulator_.stats();
  const ServerStats& s = server_stats_;
  std::ofstream out(file);
  if (!out) throw std::system_error(errno, std::generic_category(), "cannot write " + file);
  out << "{\n"
      << "  \"name\": " << json_string("drive_emulator") << ",\n"
      << "  \"endpoint\": " << json_string(endpoint().to_string()) << ",\n"
      << "  \"drives\": " << emulator_.drive_count() << ",\n"
      << "  \"run_seconds\": " << json_number(s.run_seconds) << ",\n"
      << "  \"datagrams_received\": " << e.datagrams << ",\n"
      << "  \"target_frames_accepted\": " << e.target_frames << ",\n"
      << "  \"plant_samples\": " << emulator_.plant().sample() << ",\n"
      << "  \"actual_frames\": " << e.actual_frames << ",\n"
      << "  \"frames_sent\": " << s.sent << ",\n"
      << "  \"identity_requests\": " << e.identity_requests << ",\n"
      << "  \"sessions\": " << e.sessions << ",\n"
      << "  \"control_messages\": " << e.control_messages << ",\n"
      << "  \"dropped_total\": " << e.dropped_total() << ",\n"
      << "  \"dropped\": {";
  for (int r = 0; r < kDropReasonCount; ++r) {
    out << (r == 0 ? "" : ", ") << json_string(to_string(static_cast<DropReason>(r))) << ": "
        << e.dropped[static_cast<std::size_t>(r)];
  }
  out << "},\n"
      << "  \"crc_errors\": " << e.count(DropReason::kBadCrc) << ",\n"
      << "  \"sequence_gap_frames\": " << e.sequence_gap_frames << ",\n"
      << "  \"injected\": {\"replies_dropped\": " << e.replies_dropped
      << ", \"replies_corrupted\": " << e.replies_corrupted
      << ", \"replies_delayed\": " << e.replies_delayed << "},\n"
      << "  \"replies_lost\": {\"send_would_block\": " << s.send_would_block
      << ", \"delay_queue_full\": " << s.delay_queue_full << ", \"send_errors\": " << s.send_errors
      << "},\n"
      << "  \"watchdog_trips\": " << e.watchdog_trips << ",\n"
      << "  \"link_error_trips\": " << e.link_error_trips << ",\n"
      << "  \"session_restart_stops\": " << e.session_restart_stops << ",\n"
      << "  \"drive_faults\": " << e.drive_faults << ",\n"
      << "  \"torque_limited_samples\": " << e.torque_limited << ",\n"
      << "  \"plant_non_finite\": " << e.plant_non_finite << ",\n"
      << "  \"plant_constraint_drift\": " << e.plant_constraint_drift << ",\n"
      << "  \"handle_us\": {\"mean\": " << json_number(s.handle_mean_us)
      << ", \"max\": " << json_number(s.handle_max_us) << "},\n"
      << "  \"final_states\": [";
  for (int i = 0; i < emulator_.drive_count(); ++i) {
    out << (i == 0 ? "" : ", ")
        << "{\"state\": " << json_string(dp::to_string(emulator_.drive(i).state()))
        << ", \"fault_code\": " << json_string(dp::to_string(emulator_.drive(i).fault_code()))
        << "}";
  }
  out << "]\n}\n";
}

}  // namespace pgpc::emulator
