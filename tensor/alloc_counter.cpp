#include "tensor/alloc_counter.h"

namespace comac {

namespace {
std::atomic<const std::atomic<uint64_t>*> g_counter{nullptr};
}

void register_new_counter(const std::atomic<uint64_t>* counter) { g_counter.store(counter); }

int64_t new_calls() {
  const std::atomic<uint64_t>* c = g_counter.load();
  return c ? static_cast<int64_t>(c->load(std::memory_order_relaxed)) : -1;
}

}  // namespace comac
