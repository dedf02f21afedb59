// Latte's spatial-temporal voxels: per voxel, the mean softmax and the mean entropy of the
// window's points in it (its "ST entropy": the mean of the points' entropies, not the entropy
// of the mean). Entropy is normalised by log K, so it lies in [0, 1] (Latte's prob_2_entropy).
#pragma once
#include <cstdint>

namespace comac::kernels {

// h[i] = -sum_k p_ik log(p_ik + 1e-30) / log K over n rows of probs [n, K].
void normalized_entropy(float* h, const float* probs, int64_t n, int64_t K);

// The points of each voxel, ascending (CSR): point_voxel [n] in [0, V) or -1 (not in any voxel).
// start [V + 1], points [number of points with a voxel].
void voxel_point_lists(int32_t* start, int32_t* points, const int32_t* point_voxel, int64_t n, int64_t V);

// vprob [V, K] and vent [V]: the means over each voxel's points (start / points as above) of
// probs [n, K] and of h [n], summed in double in ascending point order (any thread count gives
// the same bits). A voxel without points is an error of the caller (never made).
void voxel_average(float* vprob, float* vent, const float* probs, const float* h, const int32_t* start,
                   const int32_t* points, int64_t V, int64_t K);
// The same in one pass over the points by point_voxel (the test's reference).
void voxel_average_reference(float* vprob, float* vent, const float* probs, const float* h,
                             const int32_t* point_voxel, int64_t n, int64_t V, int64_t K);

}  // namespace comac::kernels
