#include "clock.hpp"

#include <time.h>

#include <cerrno>

namespace pgpc::loop {

std::int64_t MonotonicClock::now_ns() noexcept {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1000000000 + t.tv_nsec;
}

bool MonotonicClock::sleep_until(std::int64_t t_ns) noexcept {
  timespec t{};
  t.tv_sec = static_cast<time_t>(t_ns / 1000000000);
  t.tv_nsec = static_cast<long>(t_ns % 1000000000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) == EINTR) {
    if (stop_requested()) return false;
  }
  return !stop_requested();
}

}  // namespace pgpc::loop
