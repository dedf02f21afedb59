// Fused batch norm + optional residual add + ReLU over [outer, C, inner] (the conv-BN-ReLU and
// BN-add-ReLU pairs of ResNet blocks):
//   y = max(0, (x - mean[c]) * invstd[c] * gamma[c] + beta[c] + r)      (r may be null)
// One output tensor instead of two or three, and fewer passes over memory each way. Kept apart
// from kernels/batch_norm.h (whose kernels stay as they are).
//
// Sums run per (outer, channel) plane in blocks of kBnBlock values: float partials in 16
// independent lanes (vectorisable without reassociation), each block added into a double.
// The statistics shift by the channel's first value (sums of x - K and (x - K)^2), so a mean
// large against the spread costs no precision. Plane and block structure depend on the shape
// only: bit-identical at any thread count. With outer == 1 (batch size 1, the nets' case) a
// channel's statistics and its apply pass run back to back while the plane is in cache.
#pragma once
#include <cstdint>

#include "kernels/batch_norm.h"

namespace comac::kernels {

// mean[C], var[C] (biased) of x; the same quantities as batch_norm_stats.
void bn_relu_stats(float* mean, float* var, const float* x, const BnDims& d);
// y as above with the given statistics (overwrites y).
void bn_relu_apply(float* y, const float* x, const float* r, const float* mean, const float* invstd,
                   const float* gamma, const float* beta, const BnDims& d);
// Batch statistics, then y: mean, var (biased) are written for the caller (running update);
// invstd[c] = 1 / sqrt(var[c] + eps).
void bn_relu_forward_batch(float* y, float* mean, float* var, float* invstd, const float* x, const float* r,
                           const float* gamma, const float* beta, float eps, const BnDims& d);
// Backward: g = dy where y > 0; dr += g; dx, dgamma, dbeta accumulate the batch-norm
// gradient of g (as batch_norm_backward). Any of dx, dr, dgamma, dbeta may be null.
void bn_relu_backward(float* dx, float* dr, float* dgamma, float* dbeta, const float* dy, const float* y,
                      const float* x, const float* mean, const float* invstd, const float* gamma, const BnDims& d,
                      bool batch_stats);

// The per-channel scale = gamma * invstd and shift = beta - mean * scale of the apply pass
// (y = max(x * scale + shift, 0)): a consumer that folds the BN + ReLU into its input reads x
// with these (kernels/conv2d.h BnReluPreop) and the output is never stored.
void bn_relu_scale_shift(float* scale, float* shift, const float* mean, const float* invstd, const float* gamma,
                         const float* beta, int64_t channels);
// bn_relu_backward (no residual) for such an unstored output: the mask y > 0 is recomputed
// as x * scale + shift > 0, the same float operations that made y. dx may be dy itself: the
// gradient then overwrites dy in place (a caller that owns dy saves a buffer).
void bn_relu_backward_recompute(float* dx, float* dgamma, float* dbeta, const float* dy, const float* x,
                                const float* mean, const float* invstd, const float* gamma, const float* scale,
                                const float* shift, const BnDims& d, bool batch_stats);

// Plain double-precision references.
void bn_relu_forward_reference(float* y, const float* x, const float* r, const float* mean, const float* invstd,
                               const float* gamma, const float* beta, const BnDims& d);
void bn_relu_backward_reference(float* dx, float* dr, float* dgamma, float* dbeta, const float* dy, const float* y,
                                const float* x, const float* mean, const float* invstd, const float* gamma,
                                const BnDims& d, bool batch_stats);

}  // namespace comac::kernels
