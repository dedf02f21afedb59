// Dense 2-D convolution on NCHW float32 (dilation 1, groups 1):
//   y[n, co, oh, ow] = b[co] + sum_{ci, kh, kw} w[co, ci, kh, kw] * x[n, ci, oh*sh - ph + kh, ow*sw - pw + kw]
// with x read as zero outside [0, H) x [0, W).
//   x [N, Ci, H, W], w [Co, Ci, Kh, Kw], b [Co] (may be null), y [N, Co, Ho, Wo],
//   Ho = (H + 2 ph - Kh) / sh + 1, Wo = (W + 2 pw - Kw) / sw + 1.
//
// Fast path: im2col over bands of output rows, one Eigen GEMM per band (serial, inside an
// OpenMP loop over bands). The tiling depends on the shape only, never on the thread count,
// and every reduction runs in a fixed order, so results are bit-identical at any thread count.
// Scratch comes from the calling threads' arenas. Each fast kernel has a plain reference
// (direct loops, double accumulation) beside it.
#pragma once
#include <cstdint>
#include <string>

namespace comac::kernels {

struct Conv2dShape {
  int64_t N = 1, Ci = 1, H = 1, W = 1;
  int64_t Co = 1, Kh = 1, Kw = 1;
  int64_t stride_h = 1, stride_w = 1, pad_h = 0, pad_w = 0;

  int64_t Ho() const { return (H + 2 * pad_h - Kh) / stride_h + 1; }
  int64_t Wo() const { return (W + 2 * pad_w - Kw) / stride_w + 1; }
  int64_t x_numel() const { return N * Ci * H * W; }
  int64_t w_numel() const { return Co * Ci * Kh * Kw; }
  int64_t y_numel() const { return N * Co * Ho() * Wo(); }
  double flops() const { return 2.0 * N * Co * Ho() * Wo() * Ci * Kh * Kw; }  // multiply-adds x 2
  std::string str() const;  // "x[1,64,151,240] w[64,64,3,3] stride 1x1 pad 1x1"
};
// An input pre-op: channels c >= first read as max(x * scale[c - first] + shift[c - first], 0)
// (scale null: none). Used by the concatenated-input convs (kernels/conv2d_cat.h).
struct ConvInputPreop {
  const float* scale = nullptr;
  const float* shift = nullptr;
  int64_t first = 0;
};
// Throws comac::Error naming the shape when a size or stride is not positive, a padding is
// negative, or the output would be empty (kernel larger than the padded input).
void conv2d_check(const Conv2dShape& s);

// y = conv(x, w) + b  (overwrites y)
void conv2d_forward(float* y, const float* x, const float* w, const float* b, const Conv2dShape& s);
// dx += conv^T(dy, w)
void conv2d_backward_input(float* dx, const float* dy, const float* w, const Conv2dShape& s);
// dw += dy (x) x, db += sum of dy over n, oh, ow (db may be null)
void conv2d_backward_weight(float* dw, float* db, const float* dy, const float* x, const Conv2dShape& s);

// True when the three kernels above run Winograd F(4x4, 3x3) (kernels/winograd.h) for this
// shape: 3x3, stride 1, padding 1, at least 1024 output pixels, 16 channels each way.
bool conv2d_uses_winograd(const Conv2dShape& s);

// The im2col + GEMM paths (what the two above run for shapes where Winograd does not pay).
void conv2d_forward_im2col(float* y, const float* x, const float* w, const float* b, const Conv2dShape& s);
void conv2d_backward_input_im2col(float* dx, const float* dy, const float* w, const Conv2dShape& s);
void conv2d_backward_weight_im2col(float* dw, float* db, const float* dy, const float* x, const Conv2dShape& s);

// Plain references: direct loops, double accumulation.
void conv2d_forward_reference(float* y, const float* x, const float* w, const float* b, const Conv2dShape& s);
void conv2d_backward_input_reference(float* dx, const float* dy, const float* w, const Conv2dShape& s);
void conv2d_backward_weight_reference(float* dw, float* db, const float* dy, const float* x, const Conv2dShape& s);

// The blocking the fast kernels use (exposed so that tests sweep sizes around its edges).
struct Conv2dTiling {
  int64_t rows = 1;        // output rows per band
  int64_t bands = 1;       // bands per image
  int64_t co_block = 1;    // output channels per forward / weight-gradient work item
  int64_t ci_block = 1;    // input channels per input-gradient work item
  int64_t groups = 1;      // weight gradient: bands are split into this many partial sums
};
// input_grad: the tiling of conv2d_backward_input (bands tall enough that bands two apart
// never touch the same input rows, which lets two phases scatter without races).
Conv2dTiling conv2d_tiling(const Conv2dShape& s, bool input_grad = false);

}  // namespace comac::kernels
