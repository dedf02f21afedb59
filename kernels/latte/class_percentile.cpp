#include "kernels/latte/class_percentile.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "tensor/error.h"
#include "tensor/threads.h"
#include "tensor/work_counter.h"

namespace comac::kernels {

namespace {
void check_input(const float* entropy, const int32_t* cls, int64_t V, int64_t K) {
  for (int64_t v = 0; v < V; ++v) {
    COMAC_CHECK(cls[v] >= 0 && cls[v] < K, "class_percentile_filter: voxel ", v, " has class ", cls[v], " of ", K);
    COMAC_CHECK(std::isfinite(entropy[v]), "class_percentile_filter: voxel ", v, " has entropy ", entropy[v]);
  }
}
double interpolate(double lo, double hi, double frac) { return lo + (hi - lo) * frac; }
}  // namespace

// The roofline: a selection is about 2 comparisons per voxel, a compare per voxel for the
// mask; entropies and classes read, the mask written.
void class_percentile_filter(uint8_t* reliable, double* threshold, const float* entropy, const int32_t* cls,
                             int64_t V, int64_t K, double q) {
  COMAC_CHECK(q >= 0 && q <= 1, "class_percentile_filter: quantile ", q, " outside [0, 1]");
  work::Count counted({3 * V, work::kFloat * 2 * V + V});
  check_input(entropy, cls, V, K);
  // Bucket the entropies by class (counting sort), then select two order statistics per class.
  std::vector<int64_t> start(static_cast<size_t>(K + 1), 0);
  for (int64_t v = 0; v < V; ++v) start[cls[v] + 1]++;
  for (int64_t k = 0; k < K; ++k) start[k + 1] += start[k];
  std::vector<float> bucket(static_cast<size_t>(V));
  std::vector<int64_t> fill(start.begin(), start.end() - 1);
  for (int64_t v = 0; v < V; ++v) bucket[fill[cls[v]]++] = entropy[v];
#pragma omp parallel for num_threads(comac::threads_for(V, 4096)) schedule(dynamic, 1)
  for (int64_t k = 0; k < K; ++k) {
    float* b = bucket.data() + start[k];
    const int64_t n = start[k + 1] - start[k];
    if (n == 0) {
      threshold[k] = std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    const double pos = q * static_cast<double>(n - 1);
    const int64_t lo = static_cast<int64_t>(std::floor(pos));
    std::nth_element(b, b + lo, b + n);
    const double v_lo = b[lo];
    const double v_hi = lo + 1 < n ? *std::min_element(b + lo + 1, b + n) : v_lo;
    threshold[k] = interpolate(v_lo, v_hi, pos - static_cast<double>(lo));
  }
  for (int64_t v = 0; v < V; ++v) reliable[v] = static_cast<double>(entropy[v]) <= threshold[cls[v]] ? 1 : 0;
}

void class_percentile_filter_reference(uint8_t* reliable, double* threshold, const float* entropy,
                                       const int32_t* cls, int64_t V, int64_t K, double q) {
  check_input(entropy, cls, V, K);
  for (int64_t k = 0; k < K; ++k) {
    std::vector<float> e;
    for (int64_t v = 0; v < V; ++v)
      if (cls[v] == k) e.push_back(entropy[v]);
    if (e.empty()) {
      threshold[k] = std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    std::sort(e.begin(), e.end());
    const double pos = q * static_cast<double>(e.size() - 1);
    const size_t lo = static_cast<size_t>(std::floor(pos)), hi = static_cast<size_t>(std::ceil(pos));
    threshold[k] = interpolate(e[lo], e[hi], pos - static_cast<double>(lo));
  }
  for (int64_t v = 0; v < V; ++v) reliable[v] = static_cast<double>(entropy[v]) <= threshold[cls[v]] ? 1 : 0;
}

void row_argmax(int32_t* cls, const float* probs, int64_t V, int64_t K) {
  work::Count counted({V * K, work::kFloat * (V * K + V)});
  for (int64_t v = 0; v < V; ++v) {
    int32_t best = 0;
    for (int64_t k = 1; k < K; ++k)
      if (probs[v * K + k] > probs[v * K + best]) best = static_cast<int32_t>(k);
    cls[v] = best;
  }
}

}  // namespace comac::kernels
