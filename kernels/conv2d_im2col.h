// The im2col + GEMM conv2d (ConvAlgo::Im2col of kernels/conv2d.h, and what ConvAlgo::Auto runs
// wherever Winograd does not pay): im2col over bands of output rows, one Eigen GEMM per band
// (serial, inside an OpenMP loop over bands). The tiling depends on the shape only, never on
// the thread count, and every reduction runs in a fixed order, so results are bit-identical at
// any thread count. Scratch comes from the calling threads' arenas. One whole input tensor
// (kernels/conv2d.cpp stacks two parts or applies a pre-op in scratch first).
//
// Internal: callers use conv2d_forward & co (kernels/conv2d.h).
#pragma once
#include <cstdint>

#include "kernels/conv_shape.h"

namespace comac::kernels {

// y = conv(x, w) + b (overwrites y; b may be null)
void conv2d_forward_im2col(float* y, const float* x, const float* w, const float* b, const Conv2dShape& s);
// dx += conv^T(dy, w)
void conv2d_backward_input_im2col(float* dx, const float* dy, const float* w, const Conv2dShape& s);
// dw += dy (x) x, db += sum of dy over n, oh, ow (db may be null)
void conv2d_backward_weight_im2col(float* dw, float* db, const float* dy, const float* x, const Conv2dShape& s);

// The blocking (exposed so that tests sweep sizes around its edges).
struct Conv2dTiling {
  int64_t rows = 1;        // output rows per band
  int64_t bands = 1;       // bands per image
  int64_t co_block = 1;    // output channels per forward / weight-gradient work item
  int64_t ci_block = 1;    // input channels per input-gradient work item
  int64_t groups = 1;      // weight gradient: bands are split into this many partial sums
};
// input_grad: the tiling of conv2d_backward_input_im2col (bands tall enough that bands two
// apart never touch the same input rows, which lets two phases scatter without races).
Conv2dTiling conv2d_tiling(const Conv2dShape& s, bool input_grad = false);

}  // namespace comac::kernels
