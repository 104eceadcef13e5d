#pragma once
// Marks one pass of a component's loop over its samples (take, step, write), so that an
// allocation-counting build of the executables can hold the project's own code on the loop path
// to zero allocations after warm-up, apart from what Fast DDS allocates inside its calls
// (dds/fastdds_call.hpp). The shipped executables only move two thread_local counters.
//
// Where the passes are: node::SampleRelay around each run of the handler (planner, controller
// and allocator in both modes, the plant in lockstep), and SampleClockLoop::run_realtime around
// each sample.
//
// The counting build (tests/integration/CMakeLists.txt: bin/counted/) links
// tests/support/malloc_counter.cpp, which defines pgpc_loop_allocations(); node::Node writes its
// figures to the stats file ("loop_allocations"). Elsewhere the weak reference is null.

namespace pgpc {

/// Depth of the loop passes the calling thread is inside of, and how many it has opened.
inline thread_local int t_loop_pass_depth = 0;
inline thread_local unsigned long long t_loop_passes = 0;

class LoopPass {
 public:
  LoopPass() noexcept {
    ++t_loop_pass_depth;
    ++t_loop_passes;
  }
  ~LoopPass() { --t_loop_pass_depth; }
  LoopPass(const LoopPass&) = delete;
  LoopPass& operator=(const LoopPass&) = delete;
};

/// A thread's first passes are its warm-up: what they allocate is not counted.
inline constexpr unsigned long long kLoopWarmUpPasses = 20;

}  // namespace pgpc

/// The allocations made inside loop passes after each thread's warm-up, all threads together:
/// by the project's own code (`own`) and inside calls into Fast DDS (`fastdds`). Defined only in
/// the allocation-counting build (tests/support/malloc_counter.cpp).
extern "C" void pgpc_loop_allocations(unsigned long long* own, unsigned long long* fastdds)
    __attribute__((weak));
