#pragma once
// Typed DataWriter of one of the five topics (topics.hpp), QoS from a named XML profile.
//
//   dds::Writer<DriveCommand> commands(participant);           // profile pgpc_drive_command_writer
//   DriveCommand command = dds::make_sample<DriveCommand>();   // configure time
//   ...
//   if (!commands.write(command)) { /* out of bounds or refused: count it, never ignore it */ }
//
// No Fast DDS header is included: the DataWriter lives in pgpc_dds behind pimpl.
//
// Plain types (TopicTraits<T>::kPlain, the four sample-bound topics) are written on loan: the
// sample is copied into one lent from the writer's pool (DataWriter::loan_sample) and that is
// written. With data sharing on (DDS Security off, shm transport), the pool is the shared-memory
// segment that the readers on this host read: no serialization, no transport. Under DDS
// Security (data sharing refused), the loan still saves the CDR serialization; a pool with no
// free sample falls back to write() of the caller's sample.

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <new>
#include <string>

#include "dds/detail/endpoint.hpp"
#include "dds/participant.hpp"
#include "dds/topics.hpp"

namespace pgpc::dds {

template <typename T>
class Writer {
 public:
  /// Throws std::runtime_error if the profile is not in the participant's XML file or the
  /// DataWriter cannot be created.
  /// `partition`: the DDS partition of its publisher ("" the default one; pgpc/status uses
  /// one per component, see status_publisher.hpp).
  explicit Writer(Participant& participant,
                  const std::string& profile = TopicTraits<T>::kWriterProfile,
                  const std::string& partition = std::string())
      : endpoint_(participant, TopicTraits<T>::descriptor(), profile, partition) {}

  /// False when a sequence exceeds its IDL bound (nothing is sent) or Fast DDS refuses the
  /// sample (e.g. a KEEP_ALL history stayed full for max_blocking_time).
  bool write(const T& sample) noexcept {
    if (!TopicTraits<T>::within_bounds(sample)) {
      out_of_bounds_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    if constexpr (TopicTraits<T>::kPlain) {
      if (void* lent = endpoint_.loan()) {
        new (lent) T(sample);
        return endpoint_.write_loan(lent);
      }
    }
    return endpoint_.write(&sample);
  }

  /// The type is plain, so write() lends from the writer's pool.
  bool loans() const noexcept { return endpoint_.loans(); }
  /// Data sharing is on for this writer (readers on this host read its pool).
  bool data_sharing() const noexcept { return endpoint_.data_sharing(); }

  /// Matched readers now.
  std::size_t matched() const noexcept { return endpoint_.matched(); }

  /// Waits until at least `count` readers are matched; false on timeout or stop request.
  bool wait_for_matched(std::size_t count, std::chrono::milliseconds timeout) const {
    return endpoint_.wait_for_matched(count, timeout);
  }

  /// Waits until every matched reliable reader acknowledged every sample written (e.g. the
  /// last command before exit); false on timeout.
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) const {
    return endpoint_.wait_for_acknowledgments(timeout);
  }

  /// Samples refused by write() for exceeding a bound.
  std::uint64_t out_of_bounds() const noexcept {
    return out_of_bounds_.load(std::memory_order_relaxed);
  }

  static constexpr const char* topic_name() noexcept { return TopicTraits<T>::kTopic; }

 private:
  detail::WriterEndpoint endpoint_;
  std::atomic<std::uint64_t> out_of_bounds_{0};
};

}  // namespace pgpc::dds
