#include "drive_protocol/sequence.hpp"

namespace pgpc::drive_protocol {

static_assert(sequence_distance(0xFFFFFFFFu, 0u) == 1, "wrap: 0 follows 0xFFFFFFFF");
static_assert(sequence_distance(0u, 0xFFFFFFFFu) == -1, "wrap: 0xFFFFFFFF precedes 0");
static_assert(sequence_distance(5u, 5u) == 0, "duplicate");

const char* to_string(SequenceVerdict verdict) noexcept {
  switch (verdict) {
    case SequenceVerdict::kFirst:
      return "first";
    case SequenceVerdict::kNext:
      return "next";
    case SequenceVerdict::kGap:
      return "gap";
    case SequenceVerdict::kDuplicate:
      return "duplicate";
    case SequenceVerdict::kStale:
      return "stale";
  }
  return "unknown";
}

}  // namespace pgpc::drive_protocol
