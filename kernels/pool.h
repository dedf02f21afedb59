// 2-D max pooling over NCHW (ResNet's stem pool is k 3, stride 2, padding 1; any k/s/p
// works). Padding never wins: it acts as -inf. Output size floor((H + 2p - k) / s) + 1.
//
// The forward stores, per output, the flat index (h * W + w) of its argmax within the input
// plane; the backward routes each output gradient to that index. Tie rule: the first max in
// row-major window order wins (a later equal value does not replace it). A NaN in a window
// wins (the first NaN), so a NaN is never hidden behind a larger finite value.
#pragma once
#include <cstdint>

namespace comac::kernels {

struct PoolDims {
  int64_t N = 1, C = 1, H = 1, W = 1;
  int64_t kh = 3, kw = 3, sh = 2, sw = 2, ph = 1, pw = 1;
  int64_t out_h() const { return (H + 2 * ph - kh) / sh + 1; }
  int64_t out_w() const { return (W + 2 * pw - kw) / sw + 1; }
};

// Throws a comac::Error unless the geometry is valid: k, s >= 1, 0 <= p <= k / 2 (as PyTorch
// asks, so that every window holds a real input) and an output of at least 1 x 1.
void check_pool_dims(const PoolDims& d);

// y, argmax: [N, C, Ho, Wo]; x: [N, C, H, W]. argmax may be null (inference: the teacher's
// forward does not need it and skips the index bookkeeping); y is then the same up to the
// sign of a zero among tied zeros.
void max_pool2d_forward(float* y, int32_t* argmax, const float* x, const PoolDims& d);
// dx [N, C, H, W] += dy [N, C, Ho, Wo] routed through argmax.
void max_pool2d_backward(float* dx, const float* dy, const int32_t* argmax, const PoolDims& d);

// Plain references: one bounds check per window element.
void max_pool2d_forward_reference(float* y, int32_t* argmax, const float* x, const PoolDims& d);
void max_pool2d_backward_reference(float* dx, const float* dy, const int32_t* argmax, const PoolDims& d);

}  // namespace comac::kernels
