#pragma once
// Heap-allocation counter for the "step() allocates nothing" tests (Drake's LimitMalloc idea).
// malloc, calloc, realloc and aligned allocations of the calling thread are counted while a
// MallocCounter is alive on it (other threads' allocations, e.g. a DDS receive thread's, are not
// the measured code's); operator new goes through malloc in libstdc++, and Eigen's aligned
// allocator does too, so C++ and Eigen allocations are both seen. An allocation made while the
// thread is inside a call into Fast DDS (dds/fastdds_call.hpp) is counted apart as well, so a
// test can hold the project's own code to zero and report what Fast DDS allocates.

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
  /// Allocations seen since construction, everything the thread allocated.
  std::size_t count() const;
  /// Of those, the ones made inside a call into Fast DDS (dds/fastdds_call.hpp) ...
  std::size_t fastdds_count() const;
  /// ... and the others: the project's own code.
  std::size_t own_count() const { return count() - fastdds_count(); }

 private:
  std::size_t start_;
  std::size_t fastdds_start_;
};

}  // namespace pgpc::test
