#include "dds/status_readers.hpp"

#include <stdexcept>

#include <fastdds/dds/core/condition/GuardCondition.hpp>
#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/dds/subscriber/ReadCondition.hpp>

#include "dds/detail/endpoint.hpp"
#include "dds/detail/stop_condition.hpp"
#include "dds/log.hpp"
#include "dds/shutdown.hpp"

namespace pgpc::dds {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

struct StatusReaders::Impl {
  struct Partition {
    std::string name;
    std::unique_ptr<detail::ReaderEndpoint> reader;
  };
  std::vector<Partition> partitions;
  fdds::WaitSet wait_set;
  fdds::ConditionSeq active;  // capacity reserved: wait() must not allocate
  std::size_t next = 0;       // where take() looks first (round robin)
};

StatusReaders::StatusReaders(Participant& participant, const std::vector<std::string>& components,
                             const std::string& profile)
    : impl_(std::make_unique<Impl>()) {
  for (const std::string& name : components) {
    impl_->partitions.push_back(
        {name, std::make_unique<detail::ReaderEndpoint>(
                   participant, TopicTraits<ComponentStatus>::descriptor(), profile, name)});
  }
  for (auto& p : impl_->partitions) impl_->wait_set.attach_condition(p.reader->unread_condition());
  impl_->wait_set.attach_condition(detail::stop_condition());
  impl_->active.reserve(impl_->partitions.size() + 1);
}

StatusReaders::~StatusReaders() {
  impl_->wait_set.detach_condition(detail::stop_condition());
  for (auto& p : impl_->partitions) impl_->wait_set.detach_condition(p.reader->unread_condition());
}

WaitResult StatusReaders::wait(std::chrono::nanoseconds timeout) noexcept {
  if (stop_requested()) return WaitResult::kStopped;
  const auto seconds = std::chrono::duration_cast<std::chrono::seconds>(timeout);
  const eprosima::fastrtps::Duration_t duration(
      static_cast<std::int32_t>(seconds.count()),
      static_cast<std::uint32_t>((timeout - seconds).count()));
  const ReturnCode_t rc = impl_->wait_set.wait(
      impl_->active, timeout.count() > 0 ? duration : eprosima::fastrtps::Duration_t(0, 0));
  if (stop_requested()) return WaitResult::kStopped;
  if (rc == ReturnCode_t::RETCODE_TIMEOUT) return WaitResult::kTimeout;
  if (rc != ReturnCode_t::RETCODE_OK) return WaitResult::kError;
  for (auto& p : impl_->partitions) {
    if (p.reader->unread_condition().get_trigger_value()) return WaitResult::kReady;
  }
  return WaitResult::kTimeout;
}

TakeResult StatusReaders::take(ComponentStatus& sample) noexcept {
  const std::size_t n = impl_->partitions.size();
  for (std::size_t i = 0; i < n; ++i) {
    auto& p = impl_->partitions[(impl_->next + i) % n];
    for (;;) {
      const TakeResult r = p.reader->take(&sample);
      if (r == TakeResult::kNoData) break;
      if (r != TakeResult::kSample) return r;
      if (sample.name().to_string() != p.name) {
        impostors_.fetch_add(1, std::memory_order_relaxed);
        log_warn("pgpc/status: dropped a status in the name of \"%s\" from partition \"%s\"",
                 sample.name().to_string().c_str(), p.name.c_str());
        continue;
      }
      impl_->next = (impl_->next + i + 1) % n;
      return TakeResult::kSample;
    }
  }
  return TakeResult::kNoData;
}

std::size_t StatusReaders::matched() const noexcept {
  std::size_t count = 0;
  for (const auto& p : impl_->partitions) count += p.reader->matched();
  return count;
}

}  // namespace pgpc::dds
