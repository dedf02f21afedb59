// iMPA's centroid softmax weight (paper eq. 5-6): for N features z [N, F] and K class
// centroids mu [K, F],
//   w[n] = exp(<mu_{cls[n]}, z_n>) / sum_c exp(<mu_c, z_n>)
// i.e. the softmax over the centroid similarities, read at the point's predicted class.
// The fast path is a tiled GEMM [tile, F] x [F, K] followed by a stable row softmax, so the
// similarity matrix is never materialised for all N; raw and augmentation-average features
// go through one call each (or one call on their row-concatenation).
#pragma once
#include <cstdint>

namespace comac::kernels {

void centroid_weight_forward(float* w, const float* z, const float* centroids, const int32_t* cls, int64_t n,
                             int64_t f, int64_t k);
void centroid_weight_reference(float* w, const float* z, const float* centroids, const int32_t* cls, int64_t n,
                               int64_t f, int64_t k);

}  // namespace comac::kernels
