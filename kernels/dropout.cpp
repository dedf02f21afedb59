#include "kernels/dropout.h"

#include <algorithm>

#include "tensor/error.h"
#include "tensor/random.h"
#include "tensor/threads.h"

namespace comac::kernels {

namespace {
// Below this many elements of work a parallel region costs more than it saves.
constexpr int64_t kParallelMin = 32768;
}  // namespace

namespace {
void check_p(float p) {
  COMAC_CHECK(p >= 0.0f && p <= 1.0f, "dropout: probability ", p, " outside [0, 1]");
}
inline float keep_scale(float p) { return p < 1.0f ? 1.0f / (1.0f - p) : 0.0f; }
}  // namespace

uint64_t dropout_chunk_seed(uint64_t seed, int64_t chunk) {
  // splitmix64 of (seed, chunk): neighbouring chunks get unrelated generators.
  uint64_t z = seed ^ (0x9e3779b97f4a7c15ull * static_cast<uint64_t>(chunk + 1));
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

void dropout_forward(float* y, float* mask, const float* x, int64_t n, float p, uint64_t seed) {
  check_p(p);
  const float scale = keep_scale(p);
  const int64_t chunks = (n + kDropoutChunk - 1) / kDropoutChunk;
#pragma omp parallel for num_threads(comac::num_threads()) schedule(static) if (n > kParallelMin)
  for (int64_t k = 0; k < chunks; ++k) {
    Rng rng(dropout_chunk_seed(seed, k));
    const int64_t i1 = std::min(n, (k + 1) * kDropoutChunk);
    for (int64_t i = k * kDropoutChunk; i < i1; ++i) {
      const float m = rng.uniform() < p ? 0.0f : scale;
      mask[i] = m;
      y[i] = x[i] * m;
    }
  }
}

void dropout_backward(float* dx, const float* dy, const float* mask, int64_t n) {
#pragma omp parallel for num_threads(comac::num_threads()) schedule(static) if (n > 65536)
  for (int64_t i = 0; i < n; ++i) dx[i] += dy[i] * mask[i];
}

void dropout_forward_reference(float* y, float* mask, const float* x, int64_t n, float p, uint64_t seed) {
  check_p(p);
  Rng rng(0);
  for (int64_t i = 0; i < n; ++i) {
    if (i % kDropoutChunk == 0) rng = Rng(dropout_chunk_seed(seed, i / kDropoutChunk));
    const bool drop = rng.uniform() < p;
    mask[i] = drop ? 0.0f : (p < 1.0f ? 1.0f / (1.0f - p) : 0.0f);
    y[i] = drop ? 0.0f * x[i] : x[i] * mask[i];
  }
}

}  // namespace comac::kernels
