#pragma once
// Typed DataReader of one of the five topics (topics.hpp), QoS from a named XML profile.
//
//   dds::Reader<DriveState> states(participant);        // profile pgpc_drive_state_reader
//   DriveState state = dds::make_sample<DriveState>();  // configure time: capacity reserved
//   while (!dds::stop_requested()) {
//     if (states.wait(timeout) != dds::WaitResult::kReady) continue;   // or handle timeout
//     while (states.take(state) == dds::TakeResult::kSample) { ... }
//   }
//
// Waiting: a Fast DDS WaitSet with a ReadCondition (any unread sample) and the process-wide
// stop GuardCondition (shutdown.hpp) attached; no listener callback runs in a Fast DDS
// thread, and a signal or request_stop() wakes the wait at once. take() of a plain type
// (TopicTraits<T>::kPlain) takes the sample on loan (with data sharing: in the writer's
// shared-memory segment; no deserialization) and copies it into the caller's object; other types
// are deserialized into it (DataReader::take_next_sample). Neither wait() nor take() allocates
// (tests/integration/dds_allocation_test.cpp).
//
// One thread per Reader: take() and wait() share the Reader's SampleInfo and WaitSet.

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>

#include "dds/detail/endpoint.hpp"
#include "dds/endpoint_status.hpp"
#include "dds/participant.hpp"
#include "dds/topics.hpp"

namespace pgpc::dds {

template <typename T>
class Reader {
 public:
  /// Throws std::runtime_error if the profile is not in the participant's XML file or the
  /// DataReader cannot be created.
  /// `partition`: the DDS partition of its subscriber ("" the default one; pgpc/status uses
  /// one per component, see status_publisher.hpp).
  explicit Reader(Participant& participant,
                  const std::string& profile = TopicTraits<T>::kReaderProfile,
                  const std::string& partition = std::string())
      : endpoint_(participant, TopicTraits<T>::descriptor(), profile, partition) {}

  /// Takes the oldest unread sample into `sample`. kOutOfBounds: a count exceeded its array's
  /// bound; `sample` then holds garbage and must not be used.
  TakeResult take(T& sample) noexcept {
    TakeResult result;
    if constexpr (TopicTraits<T>::kPlain) {
      const void* lent = nullptr;
      result = endpoint_.take_loan(lent);
      if (result == TakeResult::kSample) {
        sample = *static_cast<const T*>(lent);
        const bool intact = endpoint_.loan_intact();
        endpoint_.return_loan();
        if (!intact) {  // overwritten in the writer's pool while copied: lost, counted
          overwritten_.fetch_add(1, std::memory_order_relaxed);
          return TakeResult::kError;
        }
      }
    } else {
      result = endpoint_.take(&sample);
    }
    if (result == TakeResult::kSample && !TopicTraits<T>::within_bounds(sample)) {
      out_of_bounds_.fetch_add(1, std::memory_order_relaxed);
      return TakeResult::kOutOfBounds;
    }
    return result;
  }

  /// Blocks until an unread sample is there, the timeout passes or a stop is requested.
  WaitResult wait(std::chrono::nanoseconds timeout) noexcept { return endpoint_.wait(timeout); }

  /// Calls `on_data` from Fast DDS's receive thread whenever samples arrive (not for those
  /// already waiting: take them yourself after this call): the lockstep hot path handles a sample
  /// where it arrived, without waking another thread (a context switch per hop saved). The callback
  /// must not throw, and must not wait for DDS traffic (that thread also receives it:
  /// acknowledgements, the other readers' samples). Calls are serialized; after set_on_data({})
  /// none is running. take() then belongs to the callback; wait() is not for this Reader any more.
  void set_on_data(std::function<void()> on_data) { endpoint_.set_on_data(std::move(on_data)); }

  /// Data sharing is on for this reader (writers on this host lend it their samples).
  bool data_sharing() const noexcept { return endpoint_.data_sharing(); }

  /// Matched writers now.
  std::size_t matched() const noexcept { return endpoint_.matched(); }

  /// Waits until at least `count` writers are matched; false on timeout or stop request.
  bool wait_for_matched(std::size_t count, std::chrono::milliseconds timeout) const {
    return endpoint_.wait_for_matched(count, timeout);
  }

  /// Samples dropped by take() for exceeding a bound.
  std::uint64_t out_of_bounds() const noexcept {
    return out_of_bounds_.load(std::memory_order_relaxed);
  }

  /// Samples lost by take() because the writer reused the lent slot while it was copied.
  std::uint64_t overwritten() const noexcept {
    return overwritten_.load(std::memory_order_relaxed);
  }

  static constexpr const char* topic_name() noexcept { return TopicTraits<T>::kTopic; }

 private:
  detail::ReaderEndpoint endpoint_;
  std::atomic<std::uint64_t> out_of_bounds_{0};
  std::atomic<std::uint64_t> overwritten_{0};
};

}  // namespace pgpc::dds
