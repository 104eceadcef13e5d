#pragma once
// Private to pgpc_dds, used by the Writer<T> and Reader<T> templates: untyped endpoints that
// hold the Fast DDS DataWriter/DataReader behind pimpl, so that the templates (and every
// component that includes them) compile without Fast DDS headers.

#include <chrono>
#include <cstddef>
#include <functional>
#include <memory>
#include <string>

#include "dds/detail/topic_descriptor.hpp"
#include "dds/endpoint_status.hpp"

namespace eprosima::fastdds::dds {
class ReadCondition;
}  // namespace eprosima::fastdds::dds

namespace pgpc::dds {
class Participant;
}  // namespace pgpc::dds

namespace pgpc::dds::detail {

class WriterEndpoint {
 public:
  WriterEndpoint(Participant& participant, const TopicDescriptor& descriptor,
                 const std::string& profile, const std::string& partition);
  ~WriterEndpoint();
  WriterEndpoint(const WriterEndpoint&) = delete;
  WriterEndpoint& operator=(const WriterEndpoint&) = delete;

  bool write(const void* sample) noexcept;
  /// A sample lent from the writer's pool (data sharing: the shared-memory segment the readers
  /// of this host read), raw memory of the type's size; nullptr when the type is not plain or
  /// the pool has no free sample now. Pass it to write_loan() (or discard_loan()).
  void* loan() noexcept;
  /// Writes a lent sample; the pool takes it back whether or not the write succeeded.
  bool write_loan(void* sample) noexcept;
  void discard_loan(void* sample) noexcept;
  /// The type is plain (loans possible) and data sharing is on for this writer (security off,
  /// shm transport, profile not OFF): readers on this host read the writer's pool.
  bool loans() const noexcept;
  bool data_sharing() const noexcept;
  std::size_t matched() const noexcept;
  bool wait_for_matched(std::size_t count, std::chrono::milliseconds timeout) const;
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class ReaderEndpoint {
 public:
  ReaderEndpoint(Participant& participant, const TopicDescriptor& descriptor,
                 const std::string& profile, const std::string& partition);
  ~ReaderEndpoint();
  ReaderEndpoint(const ReaderEndpoint&) = delete;
  ReaderEndpoint& operator=(const ReaderEndpoint&) = delete;

  TakeResult take(void* sample) noexcept;
  /// The oldest unread sample on loan (no copy, no deserialization: with data sharing it lies in
  /// the writer's segment); kSample sets `sample`, valid until return_loan(). Plain types only.
  TakeResult take_loan(const void*& sample) noexcept;
  /// After copying the lent sample: false when the writer reused its slot meanwhile (data
  /// sharing: the copy may mix two samples; DataReader::is_sample_valid).
  bool loan_intact() noexcept;
  void return_loan() noexcept;
  bool data_sharing() const noexcept;
  WaitResult wait(std::chrono::nanoseconds timeout) noexcept;
  std::size_t matched() const noexcept;
  bool wait_for_matched(std::size_t count, std::chrono::milliseconds timeout) const;
  /// Calls `on_data` from Fast DDS's receive thread when samples arrive (empty: no callback).
  /// Calls are serialized; once this returns, the previous callback is not running. Samples
  /// already waiting get no call.
  void set_on_data(std::function<void()> on_data);
  /// Triggered while an unread sample is there (for a WaitSet over several readers).
  eprosima::fastdds::dds::ReadCondition& unread_condition() noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pgpc::dds::detail
