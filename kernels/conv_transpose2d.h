// Transposed 2-D convolution with a 2x2 kernel and stride 2 (the UNet decoder's upsampling),
// NCHW float32, PyTorch's weight layout:
//   y[n, co, 2h + a, 2w + b] = bias[co] + sum_ci x[n, ci, h, w] * w[ci, co, a, b]
//   x [N, Ci, H, W], w [Ci, Co, 2, 2], bias [Co] (may be null), y [N, Co, 2H, 2W].
// The four kernel taps never overlap, so the op is four 1x1 GEMMs interleaved: per band of
// input rows, z[(co, a, b), P] = w^T x_band (one GEMM over the [Ci, 4 Co] weight matrix), then
// z is interleaved into y. Same threading and determinism rules as conv2d.
// Its own small family rather than a ConvAlgo of kernels/conv2d.h: a different weight layout
// and output size, one fast algorithm, and none of conv2d's input variants (stacked parts,
// pre-op, pixel list) arise for it; it shares the shape header (kernels/conv_shape.h).
#pragma once
#include <cstdint>

#include "kernels/conv_shape.h"

namespace comac::kernels {

// y = convT(x, w) + bias (overwrites y)
void conv_transpose2d_forward(float* y, const float* x, const float* w, const float* bias,
                              const ConvTranspose2dShape& s);
// dx += the adjoint of the forward applied to dy
void conv_transpose2d_backward_input(float* dx, const float* dy, const float* w, const ConvTranspose2dShape& s);
// dw += sum over pixels of x (x) dy, dbias += sum of dy per channel (dbias may be null)
void conv_transpose2d_backward_weight(float* dw, float* dbias, const float* dy, const float* x,
                                      const ConvTranspose2dShape& s);

// Plain references: direct loops, double accumulation.
void conv_transpose2d_forward_reference(float* y, const float* x, const float* w, const float* bias,
                                        const ConvTranspose2dShape& s);
void conv_transpose2d_backward_input_reference(float* dx, const float* dy, const float* w,
                                               const ConvTranspose2dShape& s);
void conv_transpose2d_backward_weight_reference(float* dw, float* dbias, const float* dy, const float* x,
                                                const ConvTranspose2dShape& s);

// Blocking of the fast kernels (exposed for the tests' edge sweeps).
struct ConvTranspose2dTiling {
  int64_t rows = 1;    // input rows per band
  int64_t bands = 1;   // bands per image
  int64_t groups = 1;  // weight gradient partial sums
};
ConvTranspose2dTiling conv_transpose2d_tiling(const ConvTranspose2dShape& s);

}  // namespace comac::kernels
