#include "malloc_counter.hpp"

#include <atomic>
#include <cstdlib>

#include "dds/fastdds_call.hpp"
#include "run/loop_pass.hpp"

// glibc exports its allocator under __libc_* names; defining malloc & co. in the executable
// interposes them for the whole process, so every allocation passes through here.
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
#define PGPC_COUNT_MALLOC 1
#endif

namespace {
// Per thread: a step() runs on one thread, and libraries (Fast DDS's receive and event threads)
// allocate on their own threads meanwhile; those are not the step's allocations. Plain
// thread_local integers live in the executable's static TLS, so reading them never allocates.
thread_local std::size_t t_allocations = 0;
thread_local std::size_t t_fastdds_allocations = 0;  // of t_allocations, inside Fast DDS calls
thread_local int t_active = 0;
// Inside the loop passes of the counting build's processes (run/loop_pass.hpp), every thread.
std::atomic<unsigned long long> g_loop_own{0};
std::atomic<unsigned long long> g_loop_fastdds{0};
inline void note_allocation() {
  const bool in_fastdds = pgpc::dds::t_fastdds_call_depth > 0;
  if (t_active > 0) {
    ++t_allocations;
    if (in_fastdds) ++t_fastdds_allocations;
  }
  if (pgpc::t_loop_pass_depth > 0 && pgpc::t_loop_passes > pgpc::kLoopWarmUpPasses) {
    (in_fastdds ? g_loop_fastdds : g_loop_own).fetch_add(1, std::memory_order_relaxed);
  }
}
}  // namespace

#ifdef PGPC_COUNT_MALLOC
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* ptr, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);

void* malloc(std::size_t size) {
  note_allocation();
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) {
  note_allocation();
  return __libc_calloc(count, size);
}
void* realloc(void* ptr, std::size_t size) {
  note_allocation();
  return __libc_realloc(ptr, size);
}
void* memalign(std::size_t alignment, std::size_t size) {
  note_allocation();
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  note_allocation();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  note_allocation();
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return 12;  // ENOMEM
  *out = p;
  return 0;
}
}
#endif

extern "C" void pgpc_loop_allocations(unsigned long long* own, unsigned long long* fastdds) {
  *own = g_loop_own.load(std::memory_order_relaxed);
  *fastdds = g_loop_fastdds.load(std::memory_order_relaxed);
}

namespace pgpc::test {

bool malloc_counting_available() {
#ifdef PGPC_COUNT_MALLOC
  return true;
#else
  return false;
#endif
}

MallocCounter::MallocCounter() : start_(t_allocations), fastdds_start_(t_fastdds_allocations) {
  ++t_active;
}
MallocCounter::~MallocCounter() { --t_active; }
std::size_t MallocCounter::count() const { return t_allocations - start_; }
std::size_t MallocCounter::fastdds_count() const { return t_fastdds_allocations - fastdds_start_; }

}  // namespace pgpc::test
