#include "sparse_conv/radix_sort.h"

#include <cstring>
#include <utility>

namespace comac::sparse {

void radix_sort(uint64_t* keys, uint64_t* scratch, int64_t n) {
  if (n < 2) return;
  int64_t hist[8][256];
  std::memset(hist, 0, sizeof(hist));
  for (int64_t i = 0; i < n; ++i) {
    const uint64_t k = keys[i];
    for (int d = 0; d < 8; ++d) hist[d][(k >> (8 * d)) & 0xff]++;
  }
  uint64_t* src = keys;
  uint64_t* dst = scratch;
  for (int d = 0; d < 8; ++d) {
    const int64_t* h = hist[d];
    if (h[(src[0] >> (8 * d)) & 0xff] == n) continue;  // every key has this digit
    int64_t pos[256];
    int64_t run = 0;
    for (int b = 0; b < 256; ++b) {
      pos[b] = run;
      run += h[b];
    }
    for (int64_t i = 0; i < n; ++i) {
      const uint64_t k = src[i];
      dst[pos[(k >> (8 * d)) & 0xff]++] = k;
    }
    std::swap(src, dst);
  }
  if (src != keys) std::memcpy(keys, src, sizeof(uint64_t) * n);
}

}  // namespace comac::sparse
