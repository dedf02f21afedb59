// Replaces malloc and friends in a test binary that calls malloc_calls(), counting every
// allocation made by anyone in the process (Eigen, OpenMP, the C++ runtime), and forwards
// to glibc's own allocator (__libc_*). Pulled in from the static support library only by
// binaries that reference malloc_calls(). Under AddressSanitizer (which owns malloc) the
// replacement is left out and malloc_counter_active() says so.
#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdint>

#include "tests/support/test_support.h"

extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void __libc_free(void*);
}

#if defined(__SANITIZE_ADDRESS__)
namespace comac::test {
uint64_t malloc_calls() { return 0; }
bool malloc_counter_active() { return false; }
}  // namespace comac::test
#else
namespace {
std::atomic<uint64_t> g_mallocs{0};
void count() { g_mallocs.fetch_add(1, std::memory_order_relaxed); }
}  // namespace

namespace comac::test {
uint64_t malloc_calls() { return g_mallocs.load(); }
bool malloc_counter_active() { return true; }
}  // namespace comac::test

extern "C" {
void* malloc(size_t n) {
  count();
  return __libc_malloc(n);
}
void* calloc(size_t n, size_t m) {
  count();
  return __libc_calloc(n, m);
}
void* realloc(void* p, size_t n) {
  count();
  return __libc_realloc(p, n);
}
void* memalign(size_t a, size_t n) {
  count();
  return __libc_memalign(a, n);
}
void* aligned_alloc(size_t a, size_t n) {
  count();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, size_t a, size_t n) {
  count();
  void* p = __libc_memalign(a, n);
  if (!p && n) return ENOMEM;
  *out = p;
  return 0;
}
void free(void* p) { __libc_free(p); }
}
#endif
