#pragma once
// A component's voice on pgpc/status: its lifecycle state, fault text and counters.
//
// Written in the DDS partition named after the component, which DDS Security's permissions let
// only that component's identity write (deploy/security/make_security); readers believe a status
// only from the partition of the name it carries (status_readers.hpp).
//
// Publishes at once on every state change and, from its own thread, every heartbeat period.
// The counters are atomics: the hot loop calls count_sample()/count_dropped()/
// count_deadline_miss() without locks or allocation. set_state()/set_fault() write a sample
// from the calling thread (rare: state changes only).

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>

#include "dds/participant.hpp"
#include "dds/topics.hpp"
#include "dds/writer.hpp"

namespace pgpc::dds {

class StatusPublisher {
 public:
  /// Starts in STATE_STARTING and publishes it. `component` (at most 32 characters, else
  /// std::invalid_argument) is the instance key on the topic and the partition written in.
  /// heartbeat > 0.
  StatusPublisher(Participant& participant, std::string_view component,
                  std::chrono::milliseconds heartbeat = std::chrono::milliseconds(1000),
                  const std::string& profile = TopicTraits<ComponentStatus>::kWriterProfile);
  /// Stops the heartbeat; publishes STATE_STOPPED unless the state is FAULT or STOPPED already.
  ~StatusPublisher();
  StatusPublisher(const StatusPublisher&) = delete;
  StatusPublisher& operator=(const StatusPublisher&) = delete;

  /// Publishes at once if the state changes. Leaving STATE_FAULT clears the fault text.
  void set_state(ComponentState state);
  /// STATE_FAULT with a reason (cut to 128 characters), published at once.
  void set_fault(std::string_view reason);

  void count_sample(std::uint64_t sample) noexcept {
    samples_.fetch_add(1, std::memory_order_relaxed);
    last_sample_.store(sample, std::memory_order_relaxed);
  }
  void count_dropped() noexcept { dropped_.fetch_add(1, std::memory_order_relaxed); }
  void count_deadline_miss() noexcept { deadline_misses_.fetch_add(1, std::memory_order_relaxed); }

  ComponentState state() const noexcept { return state_.load(); }
  std::uint64_t samples() const noexcept { return samples_.load(); }
  std::uint64_t dropped() const noexcept { return dropped_.load(); }
  std::uint64_t deadline_misses() const noexcept { return deadline_misses_.load(); }

  /// Publishes the current status now; false if the write failed.
  bool publish();

  /// The underlying writer, e.g. to wait until the launcher's reader is matched.
  Writer<ComponentStatus>& writer() noexcept { return writer_; }

 private:
  void heartbeat_loop();

  Writer<ComponentStatus> writer_;
  std::chrono::milliseconds heartbeat_;

  std::atomic<ComponentState> state_{STATE_STARTING};
  std::atomic<std::uint64_t> samples_{0};
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<std::uint64_t> deadline_misses_{0};
  std::atomic<std::uint64_t> last_sample_{0};

  std::mutex mutex_;  // guards message_ and stopping_
  ComponentStatus message_;
  bool stopping_ = false;
  std::condition_variable wake_;
  std::thread heartbeat_thread_;
};

const char* to_string(ComponentState state) noexcept;

}  // namespace pgpc::dds
