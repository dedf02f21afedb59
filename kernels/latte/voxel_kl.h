// Latte's cross-modal ST-voxel consistency (latte/models/hr_module.py: CR_Block): for each
// selected voxel v, the student's mean softmax over the current frame's points in it, s_v,
// is pulled towards the other modality's window mean q_v (a constant):
//   L = (1 / |sel|) sum_v w_v KL(q_v || s_v),  KL(q || s) = sum_k q_k (log q_k - log s_k).
// Entries of s below 1e-8 are raised to it with no gradient (Latte replaces zeros by 1e-8);
// a zero entry of q adds its limit, 0.
#pragma once
#include <cstdint>

namespace comac::kernels {

// p [n, K]: the student's softmax rows; start [V + 1] / points: the current points of each
// selected voxel (CSR, as voxel_point_lists); q [V, K], w [V]. Fills s [V, K]; returns L
// (0 when V = 0).
double voxel_kl_forward(float* s, const float* p, const int32_t* start, const int32_t* points, const float* q,
                        const float* w, int64_t V, int64_t K);
// dp [n, K] += g dL/dp: for each point i of voxel v, -g w_v q_vk / (s_vk |v| V) (0 where s
// was raised).
void voxel_kl_backward(float* dp, float g, const float* s, const int32_t* start, const int32_t* points,
                       const float* q, const float* w, int64_t V, int64_t K);

}  // namespace comac::kernels
