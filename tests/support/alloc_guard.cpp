#include "alloc_guard.hpp"

#include <cstdlib>
#include <new>

// Counts every heap allocation of the calling thread. Normally by interposing the C
// allocator (Eigen allocates with std::malloc, not operator new) through glibc's __libc_*
// entry points; under AddressSanitizer, which owns malloc, by replacing operator new only.

namespace {
thread_local std::size_t g_allocations = 0;
thread_local int g_counting = 0;
inline void Count() {
  if (g_counting > 0) ++g_allocations;
}
}  // namespace

#if defined(__SANITIZE_ADDRESS__)

namespace {
void* CountedNew(std::size_t size) {
  Count();
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
}  // namespace
void* operator new(std::size_t size) { return CountedNew(size); }
void* operator new[](std::size_t size) { return CountedNew(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

#else

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t size) {
  Count();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  Count();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  Count();
  return __libc_realloc(p, size);
}
void* memalign(std::size_t align, std::size_t size) {
  Count();
  return __libc_memalign(align, size);
}
void* aligned_alloc(std::size_t align, std::size_t size) {
  Count();
  return __libc_memalign(align, size);
}
int posix_memalign(void** out, std::size_t align, std::size_t size) {
  Count();
  void* p = __libc_memalign(align, size);
  if (p == nullptr) return 12;  // ENOMEM
  *out = p;
  return 0;
}
void free(void* p) { __libc_free(p); }
}

#endif

namespace rwbc::test {

std::size_t AllocationCount() { return g_allocations; }

CountAllocations::CountAllocations() : start_(g_allocations) { ++g_counting; }
CountAllocations::~CountAllocations() { --g_counting; }
std::size_t CountAllocations::count() const { return g_allocations - start_; }

}  // namespace rwbc::test
