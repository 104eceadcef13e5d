#pragma once
// Sequence counters of the link. Every sender numbers its frames of one kind with a 32-bit
// counter that increases by one per frame and wraps from 0xFFFFFFFF to 0. The receiver compares
// numbers by serial-number arithmetic (RFC 1982): the signed distance d = to - from modulo 2^32,
// read in [-2^31, 2^31). d = 1 is the next frame, d > 1 a gap (d - 1 frames lost, the frame is
// accepted), d = 0 a duplicate and d < 0 an older frame: both are dropped, never applied.

#include <cstdint>

namespace pgpc::drive_protocol {

/// (to - from) mod 2^32 as a signed number in [-2^31, 2^31) (no implementation-defined casts).
constexpr std::int64_t sequence_distance(std::uint32_t from, std::uint32_t to) noexcept {
  const std::uint32_t d = to - from;  // modulo 2^32
  return d < 0x80000000u
             ? static_cast<std::int64_t>(d)
             : static_cast<std::int64_t>(d) - static_cast<std::int64_t>(1) * 0x100000000;
}

/// The sender's side: next() gives 0, 1, 2, ... 0xFFFFFFFF, 0, 1, ...
class SequenceCounter {
 public:
  explicit SequenceCounter(std::uint32_t first = 0) noexcept : next_(first) {}
  std::uint32_t next() noexcept { return next_++; }  // unsigned: wraps to 0 by definition
  std::uint32_t peek() const noexcept { return next_; }
  void reset(std::uint32_t first = 0) noexcept { next_ = first; }

 private:
  std::uint32_t next_;
};

enum class SequenceVerdict : std::uint8_t {
  kFirst,      ///< first frame since reset(): accepted whatever its number
  kNext,       ///< last + 1: accepted
  kGap,        ///< last + d, d > 1: accepted, d - 1 frames were lost
  kDuplicate,  ///< equal to the last accepted: dropped
  kStale,      ///< older than the last accepted: dropped
};

constexpr bool accepted(SequenceVerdict v) noexcept {
  return v == SequenceVerdict::kFirst || v == SequenceVerdict::kNext || v == SequenceVerdict::kGap;
}

const char* to_string(SequenceVerdict verdict) noexcept;

/// The receiver's side.
class SequenceChecker {
 public:
  /// Classifies `sequence` and, when accepted, makes it the last accepted number.
  SequenceVerdict check(std::uint32_t sequence) noexcept {
    if (!started_) {
      started_ = true;
      last_ = sequence;
      return SequenceVerdict::kFirst;
    }
    const std::int64_t d = sequence_distance(last_, sequence);
    if (d == 0) return SequenceVerdict::kDuplicate;
    if (d < 0) return SequenceVerdict::kStale;
    last_ = sequence;
    if (d == 1) return SequenceVerdict::kNext;
    lost_ += static_cast<std::uint64_t>(d - 1);
    return SequenceVerdict::kGap;
  }
  /// Forgets the history: the next frame is kFirst (a new session).
  void reset() noexcept {
    started_ = false;
    last_ = 0;
  }
  bool started() const noexcept { return started_; }
  std::uint32_t last() const noexcept { return last_; }
  /// Frames missing in the gaps since construction (not cleared by reset()).
  std::uint64_t lost() const noexcept { return lost_; }

 private:
  bool started_ = false;
  std::uint32_t last_ = 0;
  std::uint64_t lost_ = 0;
};

}  // namespace pgpc::drive_protocol
