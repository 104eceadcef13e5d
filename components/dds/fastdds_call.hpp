#pragma once
// Marks the calls into Fast DDS on a thread, so that an allocation counter can tell the
// project's own allocations on the loop path (take, step, write) from those Fast DDS makes
// inside its calls (tests/support/malloc_counter.hpp: own_count() and fastdds_count()).
//
//   bool WriterEndpoint::write(const void* sample) noexcept {
//     const FastDdsCall call;  // what DataWriter::write allocates is Fast DDS's
//     return impl_->writer->write(...);
//   }
//
// The cost is a thread_local increment and decrement. Header only, with no Fast DDS header, so
// that the counter (which links no DDS) reads the same variable. The variable is an inline
// thread_local of static storage in the executable's static TLS: reading it never allocates.

namespace pgpc::dds {

/// Depth of the calls into Fast DDS that the calling thread is inside of (nested calls count).
inline thread_local int t_fastdds_call_depth = 0;

class FastDdsCall {
 public:
  FastDdsCall() noexcept { ++t_fastdds_call_depth; }
  ~FastDdsCall() { --t_fastdds_call_depth; }
  FastDdsCall(const FastDdsCall&) = delete;
  FastDdsCall& operator=(const FastDdsCall&) = delete;
};

}  // namespace pgpc::dds
