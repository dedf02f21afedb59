#include "kernels/latte/entropy_fusion.h"

#include <cmath>

#include "tensor/threads.h"
#include "tensor/work_counter.h"

namespace comac::kernels {

void st_point_entropy(float* out, const float* point_entropy, const int32_t* point_voxel, const float* voxel_entropy,
                      const uint8_t* reliable, int64_t n) {
  work::Count counted({0, work::kFloat * 4 * n});
  for (int64_t i = 0; i < n; ++i) {
    const int32_t v = point_voxel[i];
    out[i] = v >= 0 && reliable[v] ? voxel_entropy[v] : point_entropy[i];
  }
}

// The roofline: two exps, an add and two divides per point, 3 FLOPs per class; the
// predictions and entropies read, the fused rows written.
void entropy_fusion(float* fused, const float* p2, const float* e2, const float* p3, const float* e3, int64_t n,
                    int64_t K) {
  work::Count counted({n * (5 + 3 * K), work::kFloat * (3 * n * K + 2 * n)});
#pragma omp parallel for num_threads(comac::threads_for(n * K)) schedule(static)
  for (int64_t i = 0; i < n; ++i) {
    if (!p2) {
      for (int64_t k = 0; k < K; ++k) fused[i * K + k] = p3[i * K + k];
      continue;
    }
    const float w2 = std::exp(-e2[i]), w3 = std::exp(-e3[i]);
    const float a = w2 / (w2 + w3), b = w3 / (w2 + w3);
    for (int64_t k = 0; k < K; ++k) fused[i * K + k] = a * p2[i * K + k] + b * p3[i * K + k];
  }
}

void entropy_fusion_reference(float* fused, const float* p2, const float* e2, const float* p3, const float* e3,
                              int64_t n, int64_t K) {
  for (int64_t i = 0; i < n; ++i)
    for (int64_t k = 0; k < K; ++k) {
      if (!p2) {
        fused[i * K + k] = p3[i * K + k];
        continue;
      }
      const double w2 = std::exp(-static_cast<double>(e2[i])), w3 = std::exp(-static_cast<double>(e3[i]));
      fused[i * K + k] = static_cast<float>((w2 * p2[i * K + k] + w3 * p3[i * K + k]) / (w2 + w3));
    }
}

}  // namespace comac::kernels
