// Replaces malloc and friends in a test binary that calls malloc_calls(), counting every
// allocation made by anyone in the process (Eigen, OpenMP, the C++ runtime), and forwards
// to glibc's own allocator (__libc_*). Pulled in from the static support library only by
// binaries that reference malloc_calls(). Under AddressSanitizer (which owns malloc) the
// replacement is left out and malloc_counter_active() says so.
#include <link.h>

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstring>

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
uint64_t ignored_malloc_calls() { return 0; }
bool malloc_counter_ignore_library(const char*) { return false; }
bool malloc_counter_active() { return false; }
}  // namespace comac::test
#else
namespace {
std::atomic<uint64_t> g_mallocs{0}, g_ignored{0};
// Code range of one shared library whose own calls are counted apart (set before counting).
std::atomic<uintptr_t> g_ignore_lo{0}, g_ignore_hi{0};
inline void count(void* caller) {
  const uintptr_t a = reinterpret_cast<uintptr_t>(caller);
  if (a >= g_ignore_lo.load(std::memory_order_relaxed) && a < g_ignore_hi.load(std::memory_order_relaxed))
    g_ignored.fetch_add(1, std::memory_order_relaxed);
  else
    g_mallocs.fetch_add(1, std::memory_order_relaxed);
}
#define COUNT() count(__builtin_return_address(0))

struct Find {
  const char* name;
  uintptr_t lo = 0, hi = 0;
};
int find_library(dl_phdr_info* info, size_t, void* data) {
  Find* f = static_cast<Find*>(data);
  if (!info->dlpi_name || !std::strstr(info->dlpi_name, f->name)) return 0;
  for (int i = 0; i < info->dlpi_phnum; ++i) {
    const ElfW(Phdr)& ph = info->dlpi_phdr[i];
    if (ph.p_type == PT_LOAD && (ph.p_flags & PF_X)) {
      f->lo = info->dlpi_addr + ph.p_vaddr;
      f->hi = f->lo + ph.p_memsz;
      return 1;
    }
  }
  return 0;
}
}  // namespace

namespace comac::test {
uint64_t malloc_calls() { return g_mallocs.load(); }
uint64_t ignored_malloc_calls() { return g_ignored.load(); }
bool malloc_counter_ignore_library(const char* name) {
  Find f{name};
  dl_iterate_phdr(find_library, &f);
  g_ignore_lo.store(f.lo), g_ignore_hi.store(f.hi);
  return f.hi > f.lo;
}
bool malloc_counter_active() { return true; }
}  // namespace comac::test

extern "C" {
void* malloc(size_t n) {
  COUNT();
  return __libc_malloc(n);
}
void* calloc(size_t n, size_t m) {
  COUNT();
  return __libc_calloc(n, m);
}
void* realloc(void* p, size_t n) {
  COUNT();
  return __libc_realloc(p, n);
}
void* memalign(size_t a, size_t n) {
  COUNT();
  return __libc_memalign(a, n);
}
void* aligned_alloc(size_t a, size_t n) {
  COUNT();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, size_t a, size_t n) {
  COUNT();
  void* p = __libc_memalign(a, n);
  if (!p && n) return ENOMEM;
  *out = p;
  return 0;
}
void free(void* p) { __libc_free(p); }
}
#endif
