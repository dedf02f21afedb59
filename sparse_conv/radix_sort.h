// LSD radix sort of 64-bit keys, 8 bits a pass. All eight histograms come from one read of the
// keys, and a pass whose digit is the same in every key is skipped: site keys of one frame span
// a few dozen bits, so a sort costs 4-6 passes instead of 8. Stable, serial, deterministic.
#pragma once
#include <cstdint>

namespace comac::sparse {

// Sorts keys[0..n) ascending; scratch holds n keys. The result is in keys.
void radix_sort(uint64_t* keys, uint64_t* scratch, int64_t n);

}  // namespace comac::sparse
