#include "dds/status_publisher.hpp"

#include <algorithm>
#include <stdexcept>

#include "dds/clock.hpp"
#include "dds/log.hpp"

namespace pgpc::dds {
namespace {

constexpr std::size_t kMaxName = 32;
constexpr std::size_t kMaxFault = 128;

}  // namespace

const char* to_string(ComponentState state) noexcept {
  switch (state) {
    case STATE_STARTING:
      return "STARTING";
    case STATE_READY:
      return "READY";
    case STATE_RUNNING:
      return "RUNNING";
    case STATE_FAULT:
      return "FAULT";
    case STATE_STOPPED:
      return "STOPPED";
  }
  return "?";
}

StatusPublisher::StatusPublisher(Participant& participant, std::string_view component,
                                 std::chrono::milliseconds heartbeat, const std::string& profile)
    : writer_(participant, profile, std::string(component)), heartbeat_(heartbeat) {
  if (component.empty() || component.size() > kMaxName) {
    throw std::invalid_argument("status: component name must have 1.." + std::to_string(kMaxName) +
                                " characters, got \"" + std::string(component) + "\"");
  }
  if (heartbeat.count() <= 0) {
    throw std::invalid_argument("status: heartbeat period must be > 0 ms");
  }
  message_.name(std::string(component));
  publish();
  heartbeat_thread_ = std::thread([this] { heartbeat_loop(); });
}

StatusPublisher::~StatusPublisher() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  heartbeat_thread_.join();
  const ComponentState last = state_.load();
  if (last != STATE_FAULT && last != STATE_STOPPED) set_state(STATE_STOPPED);
  // Let the matched readers receive the final state before the writer goes away.
  writer_.wait_for_acknowledgments(std::chrono::milliseconds(200));
}

void StatusPublisher::set_state(ComponentState state) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (state_.load() == state) return;
    state_.store(state);
    if (state != STATE_FAULT) message_.fault("");
  }
  publish();
}

void StatusPublisher::set_fault(std::string_view reason) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    state_.store(STATE_FAULT);
    message_.fault(std::string(reason.substr(0, std::min(reason.size(), kMaxFault))));
  }
  publish();
}

bool StatusPublisher::publish() {
  std::lock_guard<std::mutex> lock(mutex_);
  message_.state(state_.load());
  message_.samples(samples_.load(std::memory_order_relaxed));
  message_.dropped(dropped_.load(std::memory_order_relaxed));
  message_.deadline_misses(deadline_misses_.load(std::memory_order_relaxed));
  message_.last_sample(last_sample_.load(std::memory_order_relaxed));
  message_.stamp_ns(monotonic_ns());
  const bool ok = writer_.write(message_);
  if (!ok) log_warn("status: could not publish on %s", writer_.topic_name());
  return ok;
}

void StatusPublisher::heartbeat_loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stopping_) {
    if (wake_.wait_for(lock, heartbeat_, [this] { return stopping_; })) break;
    lock.unlock();
    publish();
    lock.lock();
  }
}

}  // namespace pgpc::dds
