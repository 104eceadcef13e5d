#include "malloc_counter.hpp"

#include <atomic>
#include <cstdlib>

// glibc exports its allocator under __libc_* names; defining malloc & co. in the executable
// interposes them for the whole process, so every allocation passes through here.
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
#define PGPC_COUNT_MALLOC 1
#endif

namespace {
std::atomic<std::size_t> g_allocations{0};
std::atomic<int> g_active{0};
inline void note_allocation() {
  if (g_active.load(std::memory_order_relaxed) > 0) {
    g_allocations.fetch_add(1, std::memory_order_relaxed);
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

namespace pgpc::test {

bool malloc_counting_available() {
#ifdef PGPC_COUNT_MALLOC
  return true;
#else
  return false;
#endif
}

MallocCounter::MallocCounter() : start_(g_allocations.load()) { g_active.fetch_add(1); }
MallocCounter::~MallocCounter() { g_active.fetch_sub(1); }
std::size_t MallocCounter::count() const { return g_allocations.load() - start_; }

}  // namespace pgpc::test
