#include "kernels/comac/fusion.h"

#include <algorithm>

namespace comac::kernels {

void impa_fuse(float* p_hat, float* w_hat, const float* p, const float* p_aug, const float* w, const float* w_aug,
               const int32_t* k, const int32_t* k_aug, int64_t n, int64_t c, ImpaMode mode) {
  for (int64_t i = 0; i < n; ++i) {
    const float a = w[i], b = w_aug[i];
    float ca, cb;
    switch (mode) {
      case ImpaMode::RawOnly: ca = 1.0f, cb = 0.0f; break;
      case ImpaMode::AugOnly: ca = 0.0f, cb = 1.0f; break;
      case ImpaMode::PlainAverage: ca = cb = 0.5f; break;
      default: ca = a / (a + b), cb = b / (a + b);  // a, b > 0: softmax weights
    }
    for (int64_t j = 0; j < c; ++j) p_hat[i * c + j] = ca * p[i * c + j] + cb * p_aug[i * c + j];
    if (mode == ImpaMode::RawOnly) w_hat[i] = a;
    else if (mode == ImpaMode::AugOnly) w_hat[i] = b;
    else w_hat[i] = k[i] == k_aug[i] ? a + b : std::max(a, b);
  }
}

void xmpf_fuse(float* p_xm, const float* p2d, const float* w2d, const float* p3d, const float* w3d, int64_t n,
               int64_t c, bool plain_average) {
  for (int64_t i = 0; i < n; ++i) {
    float a = p2d ? w2d[i] : 0.0f, b = w3d[i];
    if (plain_average && p2d) a = b = 0.5f;
    const float ca = a / (a + b), cb = b / (a + b);
    for (int64_t j = 0; j < c; ++j) p_xm[i * c + j] = (p2d ? ca * p2d[i * c + j] : 0.0f) + cb * p3d[i * c + j];
  }
}

}  // namespace comac::kernels
