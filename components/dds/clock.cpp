#include "dds/clock.hpp"

#include <ctime>

namespace pgpc::dds {

std::int64_t monotonic_ns() noexcept {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::int64_t>(now.tv_sec) * 1'000'000'000 +
         static_cast<std::int64_t>(now.tv_nsec);
}

}  // namespace pgpc::dds
