// The shapes of the dense image convs (kernels/conv2d.h, kernels/conv_transpose2d.h) and of the
// kernels behind them (im2col, Winograd, the pixel-list conv), with their checks: one header
// every conv file includes, so that none includes another conv's entry points for its shape.
#pragma once
#include <cstdint>
#include <string>

namespace comac::kernels {

// conv2d, NCHW float32 (dilation 1, groups 1): x [N, Ci, H, W], w [Co, Ci, Kh, Kw], y [N, Co, Ho, Wo],
//   Ho = (H + 2 pad_h - Kh) / stride_h + 1, Wo = (W + 2 pad_w - Kw) / stride_w + 1.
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
// Throws comac::Error naming the shape when a size or stride is not positive, a padding is
// negative, or the output would be empty (kernel larger than the padded input).
void conv2d_check(const Conv2dShape& s);

// An input pre-op as the kernels take it: channels c >= first read as
// max(x * scale[c - first] + shift[c - first], 0) (scale null: none). The public descriptor
// (kernels/conv2d.h ConvInput) sets first to where its second part starts.
struct ConvInputPreop {
  const float* scale = nullptr;
  const float* shift = nullptr;
  int64_t first = 0;
};
// Throws comac::Error (prefixed with `where`) unless ca in [0, s.Ci) splits the input
// channels into two stacked parts, and a pre-op (if any) has scale and shift and starts at a
// channel of the input.
void conv_parts_check(const Conv2dShape& s, int64_t ca, const ConvInputPreop& pre, const char* where);

// conv_transpose2d, 2x2 kernel, stride 2, PyTorch's weight layout: x [N, Ci, H, W],
// w [Ci, Co, 2, 2], y [N, Co, 2H, 2W].
struct ConvTranspose2dShape {
  int64_t N = 1, Ci = 1, H = 1, W = 1, Co = 1;
  int64_t Ho() const { return 2 * H; }
  int64_t Wo() const { return 2 * W; }
  int64_t x_numel() const { return N * Ci * H * W; }
  int64_t w_numel() const { return Ci * Co * 4; }
  int64_t y_numel() const { return N * Co * Ho() * Wo(); }
  double flops() const { return 2.0 * N * H * W * Ci * Co * 4; }
  std::string str() const;  // "x[1,64,151,240] w[64,64,2,2]"
};
void conv_transpose2d_check(const ConvTranspose2dShape& s);

}  // namespace comac::kernels
