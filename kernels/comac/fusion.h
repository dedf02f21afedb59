// CoMAC's two fusion rules on plain buffers ([N, C] predictions, [N] weights).
//
// iMPA (eq. 7) and the modality weight of xMPF (eq. 8), per point j with k = argmax p_j,
// k~ = argmax p~_j and centroid weights w_j, w~_j (eq. 5-6):
//   p^_j = (w_j p_j + w~_j p~_j) / (w_j + w~_j)
//   w^_j = w_j + w~_j if k == k~, else max(w_j, w~_j)
// with the paper's ablations: raw only (p^ = p, w^ = w), aug only (p^ = p~, w^ = w~), plain
// average (p^ = (p + p~)/2, eq. 8 unchanged).
// xMPF (eq. 9): p^xM_j = (w^2D_j p^2D_j + w^3D_j p^3D_j) / (w^2D_j + w^3D_j), or the plain
// average (ablation); a missing modality (no camera) has weight zero.
#pragma once
#include <cstdint>

namespace comac::kernels {

enum class ImpaMode { Weighted, RawOnly, AugOnly, PlainAverage };

void impa_fuse(float* p_hat, float* w_hat, const float* p, const float* p_aug, const float* w, const float* w_aug,
               const int32_t* k, const int32_t* k_aug, int64_t n, int64_t c, ImpaMode mode);
// p2d / w2d may be null (2D absent): then p_xm = p3d.
void xmpf_fuse(float* p_xm, const float* p2d, const float* w2d, const float* p3d, const float* w3d, int64_t n,
               int64_t c, bool plain_average);

}  // namespace comac::kernels
