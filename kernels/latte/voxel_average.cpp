#include "kernels/latte/voxel_average.h"

#include <cmath>
#include <vector>

#include "tensor/error.h"
#include "tensor/threads.h"
#include "tensor/work_counter.h"

namespace comac::kernels {

// The roofline: per element a log, a multiply and an add (3 FLOPs; the log counted as one);
// probs read, h written.
void normalized_entropy(float* h, const float* probs, int64_t n, int64_t K) {
  work::Count counted({n * (3 * K + 1), work::kFloat * (n * K + n)});
  const double inv_log_k = 1.0 / std::log(static_cast<double>(K));
#pragma omp parallel for num_threads(comac::threads_for(n * K)) schedule(static)
  for (int64_t i = 0; i < n; ++i) {
    double s = 0.0;
    for (int64_t k = 0; k < K; ++k) {
      const double p = probs[i * K + k];
      s -= p * std::log(p + 1e-30);
    }
    h[i] = static_cast<float>(s * inv_log_k);
  }
}

void voxel_point_lists(int32_t* start, int32_t* points, const int32_t* point_voxel, int64_t n, int64_t V) {
  for (int64_t v = 0; v <= V; ++v) start[v] = 0;
  for (int64_t i = 0; i < n; ++i) {
    const int32_t v = point_voxel[i];
    COMAC_CHECK(v >= -1 && v < V, "voxel_point_lists: point ", i, " has voxel ", v, " of ", V);
    if (v >= 0) start[v + 1]++;
  }
  for (int64_t v = 0; v < V; ++v) start[v + 1] += start[v];
  std::vector<int32_t> fill(start, start + V);
  for (int64_t i = 0; i < n; ++i)
    if (point_voxel[i] >= 0) points[fill[point_voxel[i]]++] = static_cast<int32_t>(i);
}

// The roofline: an add per element and a divide per voxel output; every point's row and
// entropy read once, the voxel rows written.
void voxel_average(float* vprob, float* vent, const float* probs, const float* h, const int32_t* start,
                   const int32_t* points, int64_t V, int64_t K) {
  const int64_t m = V > 0 ? start[V] : 0;
  work::Count counted({m * (K + 1) + V * (K + 1), work::kFloat * (m * (K + 2) + V * (K + 1))});
  for (int64_t v = 0; v < V; ++v)  // checked before the parallel loop: no throw inside it
    COMAC_CHECK(start[v + 1] > start[v], "voxel_average: voxel ", v, " has no points");
#pragma omp parallel for num_threads(comac::threads_for(m * K)) schedule(static)
  for (int64_t v = 0; v < V; ++v) {
    const int32_t b = start[v], e = start[v + 1];
    double acc[64];
    std::vector<double> big;
    double* s = acc;
    if (K > 64) big.assign(static_cast<size_t>(K), 0.0), s = big.data();
    for (int64_t k = 0; k < K; ++k) s[k] = 0.0;
    double hs = 0.0;
    for (int32_t j = b; j < e; ++j) {
      const int64_t i = points[j];
      for (int64_t k = 0; k < K; ++k) s[k] += probs[i * K + k];
      hs += h[i];
    }
    const double c = e - b;
    for (int64_t k = 0; k < K; ++k) vprob[v * K + k] = static_cast<float>(s[k] / c);
    vent[v] = static_cast<float>(hs / c);
  }
}

void voxel_average_reference(float* vprob, float* vent, const float* probs, const float* h,
                             const int32_t* point_voxel, int64_t n, int64_t V, int64_t K) {
  std::vector<double> s(static_cast<size_t>(V * K), 0.0), hs(static_cast<size_t>(V), 0.0), c(static_cast<size_t>(V), 0.0);
  for (int64_t i = 0; i < n; ++i) {
    const int32_t v = point_voxel[i];
    if (v < 0) continue;
    for (int64_t k = 0; k < K; ++k) s[v * K + k] += probs[i * K + k];
    hs[v] += h[i];
    c[v] += 1.0;
  }
  for (int64_t v = 0; v < V; ++v) {
    for (int64_t k = 0; k < K; ++k) vprob[v * K + k] = static_cast<float>(s[v * K + k] / c[v]);
    vent[v] = static_cast<float>(hs[v] / c[v]);
  }
}

}  // namespace comac::kernels
