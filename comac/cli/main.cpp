#include <atomic>
#include <cstdlib>
#include <new>

#include "comac/cli/commands.h"
#include "tensor/alloc_counter.h"
#include "tensor/threads.h"

// The tool counts its operator new calls (comac soak reports allocations per frame).
namespace {
std::atomic<uint64_t> g_new_calls{0};
}
void* operator new(std::size_t n) {
  g_new_calls.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  g_new_calls.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

int main(int argc, char** argv) {
  comac::ensure_passive_wait_policy(argc, argv);
  comac::register_new_counter(&g_new_calls);
  return comac::cli::run_main(argc, argv);
}
