#pragma once
// Heap-allocation counter for the "step() allocates nothing" tests (Drake's LimitMalloc idea).
// malloc, calloc, realloc and aligned allocations of the calling thread are counted while a
// MallocCounter is alive on it (other threads' allocations, e.g. a DDS receive thread's, are not
// the measured code's); operator new goes through malloc in libstdc++, and Eigen's aligned
// allocator does too, so C++ and Eigen allocations are both seen.

#include <cstddef>

namespace pgpc::test {

/// True where the counter is active (false under sanitizers, which replace malloc).
bool malloc_counting_available();

class MallocCounter {
 public:
  MallocCounter();
  ~MallocCounter();
  MallocCounter(const MallocCounter&) = delete;
  MallocCounter& operator=(const MallocCounter&) = delete;
  /// Allocations seen since construction.
  std::size_t count() const;

 private:
  std::size_t start_;
};

}  // namespace pgpc::test
