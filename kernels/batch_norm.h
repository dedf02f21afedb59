// Batch normalisation over a tensor viewed as [outer, C, inner]: statistics per channel over
// outer * inner values. Rows [N, C] (1-D, sparse features) are outer = N, inner = 1; images
// NCHW are outer = N, inner = H * W.
//
// Reductions run over fixed chunks (independent of the thread count) with double partial
// sums added in chunk order: the result is the same bit for bit at any thread count.
#pragma once
#include <cstdint>

namespace comac::kernels {

struct BnDims {
  int64_t outer = 0, channels = 0, inner = 1;
  int64_t count() const { return outer * inner; }  // values per channel
};

// mean[C], var[C] (biased, as used to normalise) of x.
void batch_norm_stats(float* mean, float* var, const float* x, const BnDims& d);
// y = (x - mean[c]) * invstd[c] * gamma[c] + beta[c]; gamma/beta may be null (1 / 0).
void batch_norm_apply(float* y, const float* x, const float* mean, const float* invstd, const float* gamma,
                      const float* beta, const BnDims& d);
// Backward, accumulating into dx, dgamma, dbeta (each may be null). batch_stats: the
// statistics came from x itself, so the gradient flows through them too; otherwise
// (running statistics) dx = dy * gamma * invstd.
void batch_norm_backward(float* dx, float* dgamma, float* dbeta, const float* dy, const float* x, const float* mean,
                         const float* invstd, const float* gamma, const BnDims& d, bool batch_stats);
// running <- (1 - momentum) * running + momentum * batch (PyTorch's convention; SCN's 0.99
// decay is momentum 0.01); the variance is made unbiased with count / (count - 1).
void batch_norm_update_running(float* running_mean, float* running_var, const float* mean, const float* var,
                               int64_t channels, int64_t count, float momentum);

// Plain double-precision references beside the fast kernels.
void batch_norm_stats_reference(float* mean, float* var, const float* x, const BnDims& d);
void batch_norm_backward_reference(float* dx, float* dgamma, float* dbeta, const float* dy, const float* x,
                                   const float* mean, const float* invstd, const float* gamma, const BnDims& d,
                                   bool batch_stats);

// ReLU: y = max(x, 0); backward dx += dy where y > 0.
void relu_forward(float* y, const float* x, int64_t n);
void relu_backward(float* dx, const float* dy, const float* y, int64_t n);

}  // namespace comac::kernels
