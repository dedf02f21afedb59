// Dense 2-D convolution on NCHW float32 (dilation 1, groups 1), every variant behind one entry:
//   y[n, co, oh, ow] = b[co] + sum_{ci, kh, kw} w[co, ci, kh, kw] * x[n, ci, oh*sh - ph + kh, ow*sw - pw + kw]
// with x read as zero outside [0, H) x [0, W); w [Co, Ci, Kh, Kw], b [Co] (may be null), shapes
// in kernels/conv_shape.h.
//
// The input x is described by a ConvInput: one tensor, or two stacked along the channels,
// x = [head; x] (the decoder's conv(concat(skip, up)) without keeping the concatenation); an
// optional BN + ReLU pre-op on the x part, read as max(x * scale + shift, 0) (the batch norm's
// output is never stored; input gradients are then with respect to the pre-op outputs); an
// optional pixel list, y evaluated at those M pixels only, y [M, Co], pixel (r, c) being output
// (r, c) (N = 1, stride 1: the UNet's last conv, read out at the LiDAR points).
//
// ConvAlgo picks the implementation; every one gives the same values up to float rounding and
// the same bits at any thread count:
//   Im2col     im2col + GEMM over bands of output rows (kernels/conv2d_im2col.h); with a
//              pixel list, the pixels gathered into im2col rows (kernels/conv2d_at.h). Two
//              parts or a pre-op: the full-map path stacks them in arena scratch first.
//   Winograd4  F(4x4, 3x3), Winograd2 F(2x2, 3x3) (kernels/winograd.h): 3x3, stride 1,
//              padding 1, whole maps; reads the parts and applies the pre-op in place.
//   Direct     register-tiled direct loops for stride 1 and at most 4 input channels, whole
//              maps (kernels/conv2d_direct.h): the forward; its gradients are Im2col's.
//   Reference  direct loops, double accumulation (the tests' oracle).
//   Auto       Winograd4 for 3x3 stride-1 pad-1 convs with at least conv2d_winograd_min_pixels()
//              output pixels (1024 under AVX-512, else 384) and 16 channels each way; Direct
//              for stride-1 convs of at most 4 input channels and a kernel of 3 x 3 or more
//              (the stem); else Im2col (conv2d_auto_algo says which).
#pragma once
#include <cstdint>
#include <optional>

#include "kernels/conv_shape.h"

namespace comac::kernels {

enum class ConvAlgo { Auto, Im2col, Winograd4, Winograd2, Direct, Reference };
// "auto", "im2col", "winograd4", "winograd2", "direct", "reference"
const char* conv_algo_name(ConvAlgo a);

// Per-channel scale and shift of a folded batch norm (kernels/bn_relu.h bn_relu_scale_shift),
// one value per channel of the x part.
struct BnReluPreop {
  const float* scale = nullptr;
  const float* shift = nullptr;
};
// Output pixels (row, col) inside [0, H) x [0, W), int32 [count, 2].
struct ConvPixels {
  const int32_t* rc = nullptr;
  int64_t count = 0;
};

struct ConvInput {
  const float* x = nullptr;          // [N, Ci - head_channels, H, W]
  const float* head = nullptr;       // [N, head_channels, H, W], stacked before x (unused when 0)
  int64_t head_channels = 0;         // 0: x is the whole input
  std::optional<BnReluPreop> preop = std::nullopt;  // on x's channels (the head is read as it is)
  std::optional<ConvPixels> pixels = std::nullopt;  // y at these pixels only
};
// Where the input gradient goes, part by part; a null part is not computed.
struct ConvInputGrad {
  float* x = nullptr;
  float* head = nullptr;
};

// y = conv(x, w) + b (overwrites y: [N, Co, Ho, Wo], or [M, Co] with a pixel list).
void conv2d_forward(float* y, const ConvInput& in, const float* w, const float* b, const Conv2dShape& s,
                    ConvAlgo algo = ConvAlgo::Auto);
// dx += conv^T(dy, w), per part. `in` is the forward's input: its parts' values are not read,
// its layout (head_channels, pixels) is.
void conv2d_backward_input(const ConvInputGrad& dx, const float* dy, const float* w, const ConvInput& in,
                           const Conv2dShape& s, ConvAlgo algo = ConvAlgo::Auto);
// dw += dy (x) x, db += sum of dy over n and the output pixels (db may be null).
void conv2d_backward_weight(float* dw, float* db, const float* dy, const ConvInput& in, const Conv2dShape& s,
                            ConvAlgo algo = ConvAlgo::Auto);

// The algorithm Auto runs for this shape and input (never Auto).
ConvAlgo conv2d_auto_algo(const Conv2dShape& s, const ConvInput& in);
// Auto's pixel threshold for Winograd4 in this build (N * H * W of the output).
int64_t conv2d_winograd_min_pixels();
// Whether algo can run this shape and input (Winograd: 3x3 stride-1 pad-1, no pixel list).
bool conv2d_algo_applies(ConvAlgo algo, const Conv2dShape& s, const ConvInput& in);
// Throws comac::Error naming the shape (conv2d_check) or the input (split, pre-op, pixel
// list: N = 1, stride 1, every pixel inside the map) when they do not fit.
void conv2d_check(const Conv2dShape& s, const ConvInput& in);

}  // namespace comac::kernels
