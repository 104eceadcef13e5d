#pragma once
// The time base of every stamp_ns field: CLOCK_MONOTONIC in nanoseconds.

#include <cstdint>

namespace pgpc::dds {

/// CLOCK_MONOTONIC now [ns]. Comparable across the processes of one host only.
std::int64_t monotonic_ns() noexcept;

}  // namespace pgpc::dds
