// Linear layer on row-major buffers, weight in PyTorch layout [out, in]:
//   y[N, out] = x[N, in] * w[out, in]^T + b[out]       (b may be null)
// Backward accumulates: dx += dy * w; dw += dy^T * x; db += column sums of dy.
#pragma once
#include <cstdint>

namespace comac::kernels {

void linear_forward(float* y, const float* x, const float* w, const float* b, int64_t n, int64_t in, int64_t out);
void linear_backward_input(float* dx, const float* dy, const float* w, int64_t n, int64_t in, int64_t out);
void linear_backward_params(float* dw, float* db, const float* dy, const float* x, int64_t n, int64_t in,
                            int64_t out);

void linear_forward_reference(float* y, const float* x, const float* w, const float* b, int64_t n, int64_t in,
                              int64_t out);

}  // namespace comac::kernels
