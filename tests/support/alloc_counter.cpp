// Replaces the global operator new/delete of a test binary that calls operator_new_calls(),
// counting every call. Pulled in from the static support library only by such binaries.
#include <atomic>
#include <cstdlib>
#include <new>

#include "tests/support/test_support.h"

namespace {
std::atomic<uint64_t> g_news{0};
thread_local uint64_t t_news = 0;
}

namespace comac::test {
uint64_t operator_new_calls() { return g_news.load(); }
uint64_t thread_operator_new_calls() { return t_news; }
}  // namespace comac::test

void* operator new(std::size_t n) {
  g_news.fetch_add(1, std::memory_order_relaxed);
  ++t_news;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  g_news.fetch_add(1, std::memory_order_relaxed);
  ++t_news;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t n, std::align_val_t a) {
  g_news.fetch_add(1, std::memory_order_relaxed);
  ++t_news;
  std::size_t al = static_cast<std::size_t>(a);
  if (void* p = std::aligned_alloc(al, (n + al - 1) / al * al)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
