#pragma once
// The clock a SampleClockLoop runs on, injected so that tests drive the loop with a fake one.
// The processes use MonotonicClock: CLOCK_MONOTONIC (dds::monotonic_ns's base) and
// clock_nanosleep(TIMER_ABSTIME), ended early by a stop request.

#include <cstdint>

namespace pgpc::loop {

class Clock {
 public:
  virtual ~Clock() = default;
  /// [ns] on this clock's base.
  virtual std::int64_t now_ns() noexcept = 0;
  /// Sleeps until t_ns; false when a stop was requested (before or during the sleep).
  virtual bool sleep_until(std::int64_t t_ns) noexcept = 0;
  virtual bool stop_requested() noexcept = 0;
};

/// CLOCK_MONOTONIC; `stop` is asked after every interrupted sleep (dds::stop_requested in the
/// processes).
class MonotonicClock final : public Clock {
 public:
  using StopFlag = bool (*)() noexcept;
  explicit MonotonicClock(StopFlag stop) noexcept : stop_(stop) {}
  std::int64_t now_ns() noexcept override;
  bool sleep_until(std::int64_t t_ns) noexcept override;
  bool stop_requested() noexcept override { return stop_ != nullptr && stop_(); }

 private:
  StopFlag stop_;
};

}  // namespace pgpc::loop
