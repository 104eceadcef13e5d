#pragma once
// Typed DataWriter of one of the five topics (topics.hpp), QoS from a named XML profile.
//
//   dds::Writer<DriveCommand> commands(participant);           // profile pgpc_drive_command_writer
//   DriveCommand command = dds::make_sample<DriveCommand>();   // configure time
//   ...
//   if (!commands.write(command)) { /* out of bounds or refused: count it, never ignore it */ }
//
// No Fast DDS header is included: the DataWriter lives in pgpc_dds behind pimpl.

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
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
    return endpoint_.write(&sample);
  }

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
