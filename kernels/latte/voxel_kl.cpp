#include "kernels/latte/voxel_kl.h"

#include <algorithm>
#include <cmath>

#include "tensor/work_counter.h"

namespace comac::kernels {

namespace {
constexpr float kFloor = 1e-8f;
}

// The roofline: the voxel means (an add per point element, a divide per voxel element), then
// per voxel element two logs, a subtract and a multiply-add; p's rows of the voxels read, q
// and w read, s written.
double voxel_kl_forward(float* s, const float* p, const int32_t* start, const int32_t* points, const float* q,
                        const float* w, int64_t V, int64_t K) {
  const int64_t m = V > 0 ? start[V] : 0;
  work::Count counted({m * K + 6 * V * K, work::kFloat * (m * K + 3 * V * K + V)});
  if (V == 0) return 0.0;
  double loss = 0.0;
  for (int64_t v = 0; v < V; ++v) {
    const int32_t b = start[v], e = start[v + 1];
    float* sv = s + v * K;
    for (int64_t k = 0; k < K; ++k) {
      double acc = 0.0;
      for (int32_t j = b; j < e; ++j) acc += p[static_cast<int64_t>(points[j]) * K + k];
      sv[k] = static_cast<float>(acc / (e - b));
    }
    double kl = 0.0;
    for (int64_t k = 0; k < K; ++k) {
      const double qk = q[v * K + k];
      if (qk > 0) kl += qk * (std::log(qk) - std::log(static_cast<double>(std::max(sv[k], kFloor))));
    }
    loss += w[v] * kl;
  }
  return loss / static_cast<double>(V);
}

void voxel_kl_backward(float* dp, float g, const float* s, const int32_t* start, const int32_t* points,
                       const float* q, const float* w, int64_t V, int64_t K) {
  const int64_t m = V > 0 ? start[V] : 0;
  work::Count counted({3 * V * K + m * K, work::kFloat * (3 * V * K + V + 2 * m * K)});
  for (int64_t v = 0; v < V; ++v) {
    const int32_t b = start[v], e = start[v + 1];
    const double scale = -static_cast<double>(g) * w[v] / (static_cast<double>(e - b) * static_cast<double>(V));
    for (int64_t k = 0; k < K; ++k) {
      const float sk = s[v * K + k];
      if (sk < kFloor) continue;  // raised to the floor: a constant
      const float d = static_cast<float>(scale * q[v * K + k] / sk);
      for (int32_t j = b; j < e; ++j) dp[static_cast<int64_t>(points[j]) * K + k] += d;
    }
  }
}

}  // namespace comac::kernels
