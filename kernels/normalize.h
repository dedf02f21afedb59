// Row-wise L2 normalisation: y[i] = x[i] / max(||x[i]||, eps), x and y [N, F].
// Backward accumulates dx[i] += (dy[i] - y[i] <y[i], dy[i]>) / max(||x[i]||, eps)
// (for rows with ||x|| < eps the map is linear: dx += dy / eps).
#pragma once
#include <cstdint>

namespace comac::kernels {

void l2_normalize_forward(float* y, float* norms, const float* x, int64_t n, int64_t f, float eps = 1e-12f);
void l2_normalize_backward(float* dx, const float* dy, const float* y, const float* norms, int64_t n, int64_t f,
                           float eps = 1e-12f);

}  // namespace comac::kernels
