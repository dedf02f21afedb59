#include "kernels/conv_common.h"

#include <algorithm>

#include "tensor/threads.h"

namespace comac::kernels {

void add_partials_in_order(float* dst, const float* partial, int64_t groups, int64_t n) {
  constexpr int64_t kChunk = 4096;
  const int64_t chunks = ceil_div(n, kChunk);
#pragma omp parallel for num_threads(comac::threads_for(n * groups)) schedule(static)
  for (int64_t c = 0; c < chunks; ++c) {
    const int64_t i1 = std::min(n, (c + 1) * kChunk);
    for (int64_t i = c * kChunk; i < i1; ++i) {
      float acc = partial[i];
      for (int64_t g = 1; g < groups; ++g) acc += partial[g * n + i];
      dst[i] += acc;
    }
  }
}

void add_channel_sums(float* db, const float* dy, int64_t N, int64_t C, int64_t plane) {
#pragma omp parallel for num_threads(comac::threads_for(N * C * plane)) schedule(static)
  for (int64_t c = 0; c < C; ++c) {
    double acc = 0.0;
    for (int64_t n = 0; n < N; ++n) {
      const float* row = dy + (n * C + c) * plane;
      for (int64_t p = 0; p < plane; ++p) acc += row[p];
    }
    db[c] += static_cast<float>(acc);
  }
}

}  // namespace comac::kernels
