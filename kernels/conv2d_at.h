// A stride-1 conv of the channel concatenation [xa; pre(xb)] (kernels/conv2d.h ConvInput)
// evaluated at M chosen output pixels only: y[m, co] = b[co] + sum_{ci, kh, kw}
// w[co, ci, kh, kw] * x[ci, r_m - ph + kh, c_m - pw + kw], x read as zero outside [0, H) x
// [0, W). The UNet's last conv feeds nothing but the per-point read-out (Net2D), so at a
// 480 x 304 map with ~10k LiDAR points in view this is ~15x fewer multiply-adds than the
// full map, with the same values (up to float summation order) and exact gradients: the
// loss depends on the map only at those pixels.
//
//   xa [ca, H, W] (N = 1; may be null when ca = 0), xb [Ci - ca, H, W], w [Co, Ci, Kh, Kw],
//   b [Co] (may be null), pixels [M, 2] (int32 row, col inside [0, H) x [0, W)), y [M, Co].
//
// Fast path: blocks of points gathered into im2col rows in arena scratch, one serial GEMM per
// block. Forward runs blocks over OpenMP; both backward kernels run channel chunks over
// OpenMP (each chunk owns its input planes and its weight columns, so no partial sums and no
// races), every reduction in a fixed order: bit-identical at any thread count.
//
// Internal: what kernels/conv2d.h runs for a ConvInput with a pixel list (ConvAlgo::Auto /
// Im2col: the fast path; Reference: the direct loops); callers use conv2d_forward & co.
#pragma once
#include <cstdint>

#include "kernels/conv_shape.h"

namespace comac::kernels {

// Throws comac::Error naming the shape when s is not N = 1 stride 1, ca does not split the
// channels, or a pixel lies outside the map (naming the point).
void conv2d_at_check(const Conv2dShape& s, int64_t ca, const int32_t* pixels, int64_t M);

// y = conv at the pixels (overwrites y).
void conv2d_at_forward(float* y, const float* xa, const float* xb, int64_t ca, const float* w, const float* b,
                       const int32_t* pixels, int64_t M, const Conv2dShape& s, const ConvInputPreop& pre = {});
// dxa += ..., dxb += ... (either may be null); dxb is with respect to the pre-op outputs.
void conv2d_at_backward_input(float* dxa, float* dxb, int64_t ca, const float* dy, const float* w,
                              const int32_t* pixels, int64_t M, const Conv2dShape& s);
// dw += dy^T (x) gathered x, db += column sums of dy (db may be null).
void conv2d_at_backward_weight(float* dw, float* db, const float* dy, const float* xa, const float* xb, int64_t ca,
                               const int32_t* pixels, int64_t M, const Conv2dShape& s, const ConvInputPreop& pre = {});

// The order the fast kernels visit the points in: by row, then column, then index (pixels
// inside [0, H) x [0, W), as conv2d_at_check ensures). order [M].
void conv2d_at_point_order(int32_t* order, const int32_t* pixels, int64_t M, int64_t H, int64_t W);

// Plain references: direct loops, double accumulation.
void conv2d_at_forward_reference(float* y, const float* xa, const float* xb, int64_t ca, const float* w,
                                 const float* b, const int32_t* pixels, int64_t M, const Conv2dShape& s,
                                 const ConvInputPreop& pre = {});
void conv2d_at_backward_input_reference(float* dxa, float* dxb, int64_t ca, const float* dy, const float* w,
                                        const int32_t* pixels, int64_t M, const Conv2dShape& s);
void conv2d_at_backward_weight_reference(float* dw, float* db, const float* dy, const float* xa, const float* xb,
                                         int64_t ca, const int32_t* pixels, int64_t M, const Conv2dShape& s,
                                         const ConvInputPreop& pre = {});

}  // namespace comac::kernels
