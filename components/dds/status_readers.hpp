#pragma once
// pgpc/status as heard from a fixed set of components, each in the partition of its own name.
//
// Every component publishes its status in a DDS partition named after itself
// (StatusPublisher), and DDS Security's permissions let only that component's identity write
// there (deploy/security/make_security). So a status is believed only when it comes through the
// partition of the name it carries: one reader per expected component, each in that component's
// partition, and a sample whose name is not its partition's is dropped and counted (someone
// speaking for another). Fast DDS 2.9 cannot tell a reader which certificate a sample's writer
// has (get_matched_publication_data is unsupported), so the partition is what binds a status to
// an identity.
//
// One WaitSet over every reader's "unread sample" condition and the process-wide stop
// condition: wait() wakes for any of them. One thread uses an instance (take() and wait()).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "dds/endpoint_status.hpp"
#include "dds/participant.hpp"
#include "dds/topics.hpp"

namespace pgpc::dds {

class StatusReaders {
 public:
  /// One reader per name in `components` (each a partition). Throws std::runtime_error as
  /// Reader does.
  StatusReaders(Participant& participant, const std::vector<std::string>& components,
                const std::string& profile = TopicTraits<ComponentStatus>::kReaderProfile);
  ~StatusReaders();
  StatusReaders(const StatusReaders&) = delete;
  StatusReaders& operator=(const StatusReaders&) = delete;

  /// Blocks until any reader has an unread sample, the timeout passes or a stop is requested.
  WaitResult wait(std::chrono::nanoseconds timeout) noexcept;
  /// The next unread status of any component; a sample whose name differs from its partition's
  /// is counted (impostors()) and skipped.
  TakeResult take(ComponentStatus& sample) noexcept;
  /// Statuses dropped because their name was not their partition's.
  std::uint64_t impostors() const noexcept { return impostors_.load(std::memory_order_relaxed); }
  /// Matched writers over every partition.
  std::size_t matched() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::atomic<std::uint64_t> impostors_{0};  // read from other threads (stats)
};

}  // namespace pgpc::dds
