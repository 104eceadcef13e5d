#include "dds/detail/endpoint.hpp"

#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

#include <fastdds/dds/core/LoanableSequence.hpp>
#include <fastdds/dds/core/condition/GuardCondition.hpp>
#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/dds/core/status/PublicationMatchedStatus.hpp>
#include <fastdds/dds/core/status/SubscriptionMatchedStatus.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/ReadCondition.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include <fastdds/dds/log/Log.hpp>

#include "dds/detail/participant_impl.hpp"
#include "dds/detail/stop_condition.hpp"
#include "dds/fastdds_call.hpp"
#include "dds/shutdown.hpp"

namespace pgpc::dds {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

const char* to_string(TakeResult result) noexcept {
  switch (result) {
    case TakeResult::kSample:
      return "sample";
    case TakeResult::kNoData:
      return "no data";
    case TakeResult::kOutOfBounds:
      return "out of bounds";
    case TakeResult::kError:
      return "error";
  }
  return "?";
}

const char* to_string(WaitResult result) noexcept {
  switch (result) {
    case WaitResult::kReady:
      return "ready";
    case WaitResult::kTimeout:
      return "timeout";
    case WaitResult::kStopped:
      return "stopped";
    case WaitResult::kError:
      return "error";
  }
  return "?";
}

namespace detail {
namespace {

constexpr auto kMatchPoll = std::chrono::milliseconds(10);

eprosima::fastrtps::Duration_t to_duration(std::chrono::nanoseconds t) noexcept {
  if (t.count() <= 0) return eprosima::fastrtps::Duration_t(0, 0);
  const auto seconds = std::chrono::duration_cast<std::chrono::seconds>(t);
  const auto rest = t - seconds;
  return eprosima::fastrtps::Duration_t(static_cast<std::int32_t>(seconds.count()),
                                        static_cast<std::uint32_t>(rest.count()));
}

// Polls `matched` until it reports `count` peers, the timeout passes or a stop is requested.
// Matching happens once at start-up: a 10 ms poll costs nothing and needs no listener thread.
template <typename Matched>
bool poll_matched(const Matched& matched, std::size_t count, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (matched() >= count) return true;
    if (stop_requested() || std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(kMatchPoll);
  }
}

std::string with_partition(const std::string& partition) {
  return partition.empty() ? std::string() : " in partition \"" + partition + "\"";
}

/// Why Fast DDS may have refused an endpoint.
std::string refusal(const ParticipantImpl& p) {
  return p.options.security ? "DDS Security: the permissions of this participant (" +
                                  p.options.security->permissions +
                                  ") do not allow it, or the Fast DDS log above says why"
                            : "the Fast DDS log above says why";
}

/// Fast DDS can lend samples of the topic's type (fastddsgen marked it plain: topics.hpp).
bool plain_type(const ParticipantImpl& p, const fdds::Topic& topic) {
  const fdds::TypeSupport type = p.participant->find_type(topic.get_type_name());
  return !type.empty() && type->is_plain();
}

}  // namespace

// ---------------------------------------------------------------------------------------------

struct WriterEndpoint::Impl {
  std::shared_ptr<ParticipantImpl> participant;
  fdds::Publisher* publisher = nullptr;
  fdds::DataWriter* writer = nullptr;
  bool plain = false;
  bool data_sharing = false;
};

WriterEndpoint::WriterEndpoint(Participant& participant, const TopicDescriptor& descriptor,
                               const std::string& profile, const std::string& partition)
    : impl_(std::make_unique<Impl>()) {
  impl_->participant = participant.impl();
  ParticipantImpl& p = *impl_->participant;
  fdds::Topic& topic = p.topic(descriptor);

  fdds::DataWriterQos qos;
  fdds::Publisher& publisher = p.publisher_for(partition);
  if (publisher.get_datawriter_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("QoS profiles " + p.options.qos_file + ": no data_writer profile \"" +
                             profile + "\" (topic " + descriptor.topic_name + ")");
  }
  // Fast DDS refuses data sharing under DDS Security's protection.
  if (p.options.transport == Transport::kUdp || p.options.security) qos.data_sharing().off();
  impl_->plain = plain_type(p, topic);
  impl_->data_sharing = qos.data_sharing().kind() != fdds::OFF && impl_->plain;

  impl_->publisher = &publisher;
  impl_->writer = publisher.create_datawriter(&topic, qos);
  if (impl_->writer == nullptr) {
    eprosima::fastdds::dds::Log::Flush();
    throw std::runtime_error(std::string("cannot create the writer of ") + descriptor.topic_name +
                             with_partition(partition) + " with profile \"" + profile + "\" (" +
                             p.where() + "); " + refusal(p));
  }
}

WriterEndpoint::~WriterEndpoint() { impl_->publisher->delete_datawriter(impl_->writer); }

bool WriterEndpoint::write(const void* sample) noexcept {
  const FastDdsCall call;
  // DataWriter::write takes void* but only reads the sample.
  return impl_->writer->write(const_cast<void*>(sample));
}

void* WriterEndpoint::loan() noexcept {
  if (!impl_->plain) return nullptr;
  const FastDdsCall call;
  void* sample = nullptr;
  if (impl_->writer->loan_sample(sample) != ReturnCode_t::RETCODE_OK) return nullptr;
  return sample;
}

bool WriterEndpoint::write_loan(void* sample) noexcept {
  const FastDdsCall call;
  if (impl_->writer->write(sample)) return true;
  // A failed write leaves the sample lent to us (DataWriter::loan_sample).
  impl_->writer->discard_loan(sample);
  return false;
}

void WriterEndpoint::discard_loan(void* sample) noexcept {
  const FastDdsCall call;
  impl_->writer->discard_loan(sample);
}

bool WriterEndpoint::loans() const noexcept { return impl_->plain; }

bool WriterEndpoint::data_sharing() const noexcept { return impl_->data_sharing; }

std::size_t WriterEndpoint::matched() const noexcept {
  fdds::PublicationMatchedStatus status;
  if (impl_->writer->get_publication_matched_status(status) != ReturnCode_t::RETCODE_OK) return 0;
  return status.current_count > 0 ? static_cast<std::size_t>(status.current_count) : 0;
}

bool WriterEndpoint::wait_for_matched(std::size_t count, std::chrono::milliseconds timeout) const {
  return poll_matched([this] { return matched(); }, count, timeout);
}

bool WriterEndpoint::wait_for_acknowledgments(std::chrono::milliseconds timeout) const {
  return impl_->writer->wait_for_acknowledgments(to_duration(timeout)) == ReturnCode_t::RETCODE_OK;
}

// ---------------------------------------------------------------------------------------------

// on_data_available in Fast DDS's receive thread: the sample is handled where it arrived, with
// no hand-off (and context switch) to the component's thread.
struct DataListener final : fdds::DataReaderListener {
  std::mutex mutex;  // serializes the calls and set_on_data()
  std::function<void()> on_data;
  void on_data_available(fdds::DataReader* /*reader*/) override {
    std::lock_guard<std::mutex> lock(mutex);
    if (on_data) on_data();
  }
};

struct ReaderEndpoint::Impl {
  std::shared_ptr<ParticipantImpl> participant;
  // Only ever holds loans: take() lends into it while it is empty (its element type is never
  // used, so never allocated), return_loan() empties it again.
  fdds::LoanableSequence<char> loaned;
  fdds::SampleInfoSeq loaned_info;
  bool has_loan = false;
  bool data_sharing = false;
  DataListener listener;
  fdds::Subscriber* subscriber = nullptr;
  fdds::DataReader* reader = nullptr;
  fdds::ReadCondition* unread = nullptr;
  fdds::WaitSet wait_set;
  fdds::ConditionSeq active;  // capacity reserved: wait() must not allocate
  fdds::SampleInfo info;
};

ReaderEndpoint::ReaderEndpoint(Participant& participant, const TopicDescriptor& descriptor,
                               const std::string& profile, const std::string& partition)
    : impl_(std::make_unique<Impl>()) {
  impl_->participant = participant.impl();
  ParticipantImpl& p = *impl_->participant;
  fdds::Topic& topic = p.topic(descriptor);

  fdds::DataReaderQos qos;
  fdds::Subscriber& subscriber = p.subscriber_for(partition);
  if (subscriber.get_datareader_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("QoS profiles " + p.options.qos_file + ": no data_reader profile \"" +
                             profile + "\" (topic " + descriptor.topic_name + ")");
  }
  if (p.options.transport == Transport::kUdp || p.options.security) qos.data_sharing().off();
  impl_->data_sharing = qos.data_sharing().kind() != fdds::OFF && plain_type(p, topic);

  impl_->subscriber = &subscriber;
  impl_->reader = subscriber.create_datareader(&topic, qos);
  if (impl_->reader == nullptr) {
    eprosima::fastdds::dds::Log::Flush();
    throw std::runtime_error(std::string("cannot create the reader of ") + descriptor.topic_name +
                             with_partition(partition) + " with profile \"" + profile + "\" (" +
                             p.where() + "); " + refusal(p));
  }
  impl_->unread = impl_->reader->create_readcondition(
      fdds::NOT_READ_SAMPLE_STATE, fdds::ANY_VIEW_STATE, fdds::ANY_INSTANCE_STATE);
  if (impl_->unread == nullptr) {
    subscriber.delete_datareader(impl_->reader);
    throw std::runtime_error(std::string("cannot create the read condition of ") +
                             descriptor.topic_name);
  }
  impl_->wait_set.attach_condition(*impl_->unread);
  impl_->wait_set.attach_condition(stop_condition());
  impl_->active.reserve(4);
}

ReaderEndpoint::~ReaderEndpoint() {
  impl_->reader->set_listener(nullptr, fdds::StatusMask::none());
  return_loan();
  impl_->wait_set.detach_condition(stop_condition());
  impl_->wait_set.detach_condition(*impl_->unread);
  impl_->reader->delete_readcondition(impl_->unread);
  impl_->subscriber->delete_datareader(impl_->reader);
}

TakeResult ReaderEndpoint::take(void* sample) noexcept {
  const FastDdsCall call;
  for (;;) {
    const ReturnCode_t rc = impl_->reader->take_next_sample(sample, &impl_->info);
    if (rc == ReturnCode_t::RETCODE_NO_DATA) return TakeResult::kNoData;
    if (rc != ReturnCode_t::RETCODE_OK) return TakeResult::kError;
    // Instance state changes (a writer gone, a disposal) come without data: skip them.
    if (impl_->info.valid_data) return TakeResult::kSample;
  }
}

TakeResult ReaderEndpoint::take_loan(const void*& sample) noexcept {
  const FastDdsCall call;
  return_loan();
  for (;;) {
    const ReturnCode_t rc = impl_->reader->take(impl_->loaned, impl_->loaned_info, 1);
    if (rc == ReturnCode_t::RETCODE_NO_DATA) return TakeResult::kNoData;
    if (rc != ReturnCode_t::RETCODE_OK) return TakeResult::kError;
    impl_->has_loan = true;
    if (impl_->loaned.length() == 1 && impl_->loaned_info[0].valid_data) {
      sample = impl_->loaned.buffer()[0];
      return TakeResult::kSample;
    }
    // Instance state changes (a writer gone, a disposal) come without data: skip them.
    return_loan();
  }
}

bool ReaderEndpoint::loan_intact() noexcept {
  if (!impl_->has_loan || impl_->loaned.length() != 1) return false;
  const FastDdsCall call;
  return impl_->reader->is_sample_valid(impl_->loaned.buffer()[0], &impl_->loaned_info[0]);
}

void ReaderEndpoint::return_loan() noexcept {
  if (!impl_->has_loan) return;
  const FastDdsCall call;
  impl_->reader->return_loan(impl_->loaned, impl_->loaned_info);
  impl_->has_loan = false;
}

bool ReaderEndpoint::data_sharing() const noexcept { return impl_->data_sharing; }

WaitResult ReaderEndpoint::wait(std::chrono::nanoseconds timeout) noexcept {
  if (stop_requested()) return WaitResult::kStopped;
  const ReturnCode_t rc = [&] {
    const FastDdsCall call;
    return impl_->wait_set.wait(impl_->active, to_duration(timeout));
  }();
  if (stop_requested()) return WaitResult::kStopped;
  if (rc == ReturnCode_t::RETCODE_TIMEOUT) return WaitResult::kTimeout;
  if (rc != ReturnCode_t::RETCODE_OK) return WaitResult::kError;
  return impl_->unread->get_trigger_value() ? WaitResult::kReady : WaitResult::kTimeout;
}

std::size_t ReaderEndpoint::matched() const noexcept {
  fdds::SubscriptionMatchedStatus status;
  if (impl_->reader->get_subscription_matched_status(status) != ReturnCode_t::RETCODE_OK) {
    return 0;
  }
  return status.current_count > 0 ? static_cast<std::size_t>(status.current_count) : 0;
}

bool ReaderEndpoint::wait_for_matched(std::size_t count, std::chrono::milliseconds timeout) const {
  return poll_matched([this] { return matched(); }, count, timeout);
}

void ReaderEndpoint::set_on_data(std::function<void()> on_data) {
  const bool on = static_cast<bool>(on_data);
  {
    std::lock_guard<std::mutex> lock(impl_->listener.mutex);
    impl_->listener.on_data = std::move(on_data);
  }
  impl_->reader->set_listener(on ? &impl_->listener : nullptr,
                              on ? fdds::StatusMask::data_available() : fdds::StatusMask::none());
}

fdds::ReadCondition& ReaderEndpoint::unread_condition() noexcept { return *impl_->unread; }

}  // namespace detail
}  // namespace pgpc::dds
