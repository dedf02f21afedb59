#include "kernels/comac/centroid_weight.h"

#include <algorithm>
#include <cmath>

#include "kernels/fast_exp.h"
#include "kernels/gemm.h"
#include "tensor/arena.h"
#include "tensor/error.h"
#include "tensor/threads.h"
#include "tensor/work_counter.h"

namespace comac::kernels {

namespace {
constexpr int64_t kTile = 512;  // rows per GEMM tile: [512, K] logits stay in L1/L2

void check_args(const int32_t* cls, int64_t n, int64_t k, float temperature) {
  COMAC_CHECK(std::isfinite(temperature) && temperature > 0.0f, "centroid_weight: temperature ", temperature,
              ", expected > 0");
  for (int64_t i = 0; i < n; ++i)
    COMAC_CHECK(cls[i] >= 0 && cls[i] < k, "centroid_weight: class[", i, "] = ", cls[i], " outside [0, ", k, ")");
}
}  // namespace

// The roofline (tensor/work_counter.h): the [n, k] dot products (2 n k f), then per logit a
// max, a subtract, a divide, an exp and an add (5), and a divide per point; z, the centroids and
// the classes read, w written.
void centroid_weight_forward(float* w, const float* z, const float* centroids, const int32_t* cls, int64_t n,
                             int64_t f, int64_t k, float temperature) {
  work::Count counted(work::contraction(n * k * f, work::kFloat * (n * f + k * f + 2 * n), 5 * n * k + n));
  check_args(cls, n, k, temperature);
  const int64_t tiles = (n + kTile - 1) / kTile;
#pragma omp parallel for num_threads(comac::threads_for(n * k * f, 1 << 16)) schedule(static)
  for (int64_t t = 0; t < tiles; ++t) {
    Arena& arena = thread_arena();
    Arena::Scope scope(arena);
    const int64_t r0 = t * kTile, rows = std::min(kTile, n - r0);
    float* logits = arena.alloc<float>(static_cast<size_t>(rows * k));
    gemm(logits, z + r0 * f, centroids, {.M = rows, .N = k, .K = f, .trans_b = true});
    // Shift each row by its max and scale by 1/T in place, then the exps in one flat loop over
    // the tile (fast_exp vectorises across rows; a row of K classes is too short a loop).
    // (x / 1.0f is exact: T = 1 gives the bits of the unscaled softmax)
    for (int64_t i = 0; i < rows; ++i) {
      float* l = logits + i * k;
      float m = l[0];
      for (int64_t c = 1; c < k; ++c) m = std::max(m, l[c]);
      for (int64_t c = 0; c < k; ++c) l[c] = (l[c] - m) / temperature;
    }
    for (int64_t j = 0; j < rows * k; ++j) logits[j] = fast_exp(logits[j]);
    for (int64_t i = 0; i < rows; ++i) {
      const float* e = logits + i * k;
      double s = 0.0;
      for (int64_t c = 0; c < k; ++c) s += e[c];
      w[r0 + i] = static_cast<float>(e[cls[r0 + i]] / s);
    }
  }
}

void centroid_weight_reference(float* w, const float* z, const float* centroids, const int32_t* cls, int64_t n,
                               int64_t f, int64_t k, float temperature) {
  check_args(cls, n, k, temperature);
  for (int64_t i = 0; i < n; ++i) {
    double num = 0.0, den = 0.0;
    for (int64_t c = 0; c < k; ++c) {
      double dot = 0.0;
      for (int64_t j = 0; j < f; ++j) dot += static_cast<double>(z[i * f + j]) * centroids[c * f + j];
      den += std::exp(dot / temperature);
      if (c == cls[i]) num = std::exp(dot / temperature);
    }
    w[i] = static_cast<float>(num / den);
  }
}

}  // namespace comac::kernels
