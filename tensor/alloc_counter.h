// A hook for counting heap allocations: an executable that replaces operator new (the comac
// tool does) registers its counter here, and library code (comac soak) reads it.
#pragma once
#include <atomic>
#include <cstdint>

namespace comac {

void register_new_counter(const std::atomic<uint64_t>* counter);
// Calls of operator new counted so far, or -1 when no counter is registered.
int64_t new_calls();

}  // namespace comac
