// Latte's cross-modal pseudo-label fusion: each point's 2D and 3D predictions weighted by
// exp(-entropy), the entropy being its ST voxel's where that voxel is reliable and the
// point's own otherwise (latte/tta/tools/latte.py).
#pragma once
#include <cstdint>

namespace comac::kernels {

// out[i] = voxel >= 0 && reliable[voxel] ? voxel_entropy[voxel] : point_entropy[i], with
// voxel = point_voxel[i] (-1: the point is in no voxel, out of range).
void st_point_entropy(float* out, const float* point_entropy, const int32_t* point_voxel, const float* voxel_entropy,
                      const uint8_t* reliable, int64_t n);

// fused [n, K] = (w2 p2 + w3 p3) / (w2 + w3) per row, w = exp(-e); p2 null (no camera): p3.
void entropy_fusion(float* fused, const float* p2, const float* e2, const float* p3, const float* e3, int64_t n,
                    int64_t K);
// The same with the weights worked out per element (the test's reference).
void entropy_fusion_reference(float* fused, const float* p2, const float* e2, const float* p3, const float* e3,
                              int64_t n, int64_t K);

}  // namespace comac::kernels
