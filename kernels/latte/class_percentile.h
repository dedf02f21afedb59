// Latte's reliability filter on ST voxels: each voxel's class is the argmax of its mean
// softmax; per class, the voxels whose ST entropy is above the class's q-quantile of ST
// entropy are unreliable (latte/data/utils/refine_pseudo_labels.py: refine_ety).
#pragma once
#include <cstdint>

namespace comac::kernels {

// cls [V] in [0, K). threshold [K]: the q-quantile (0 <= q <= 1) of the entropies of each
// class's voxels, linear between order statistics as torch.quantile (position q (n - 1));
// NaN for a class without voxels. reliable[v] = entropy[v] <= threshold[cls[v]].
void class_percentile_filter(uint8_t* reliable, double* threshold, const float* entropy, const int32_t* cls,
                             int64_t V, int64_t K, double q);
// The same by sorting each class's entropies whole (the test's reference).
void class_percentile_filter_reference(uint8_t* reliable, double* threshold, const float* entropy,
                                       const int32_t* cls, int64_t V, int64_t K, double q);

// cls[v] = argmax of row v of probs [V, K] (the first of equal maxima).
void row_argmax(int32_t* cls, const float* probs, int64_t V, int64_t K);

}  // namespace comac::kernels
