// Pieces shared by the conv2d and conv_transpose2d kernels: block arithmetic and the
// fixed-order reductions of their weight and bias gradients.
#pragma once
#include <cstdint>

#include "tensor/threads.h"

namespace comac::kernels {

inline int64_t ceil_div(int64_t a, int64_t b) { return (a + b - 1) / b; }
// A block size <= max_block that cuts n into equal-ish blocks.
inline int64_t balanced_block(int64_t n, int64_t max_block) { return ceil_div(n, ceil_div(n, max_block)); }

// body(it) for it in [0, items), over OpenMP (dynamic, one item at a time) when there are two
// items or more. A single item runs on the calling thread outside any parallel region, so a
// GEMM inside it can use the threads itself (in a one-item region it runs serially while the
// other thread spins beside it).
template <class Body>
void for_each_item(int64_t items, const Body& body) {
  if (items < 2 || comac::num_threads() < 2) {
    for (int64_t it = 0; it < items; ++it) body(it);
    return;
  }
#pragma omp parallel for num_threads(comac::num_threads()) schedule(dynamic, 1)
  for (int64_t it = 0; it < items; ++it) body(it);
}

// dst[i] += partial[0][i] + partial[1][i] + ... + partial[groups-1][i], summed in group order
// (partials stored one after the other, n floats each): the same bits at any thread count.
void add_partials_in_order(float* dst, const float* partial, int64_t groups, int64_t n);
// db[c] += sum over n, p of dy[n, c, p] (dy [N, C, plane]), accumulated in double.
void add_channel_sums(float* db, const float* dy, int64_t N, int64_t C, int64_t plane);

}  // namespace comac::kernels
