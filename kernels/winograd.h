// Winograd convolution for 3x3, stride 1, padding 1 (the convs that carry most of the 2D
// network's FLOPs), F(m x m, 3 x 3) with m = 4 (6x6 input tiles, 36 products for 16 outputs:
// 4x fewer multiplies than direct) or m = 2 (4x4 tiles, 2.25x fewer, smaller rounding error).
//
//   y[n, co] = sum_ci  A^T [ (G w[co, ci] G^T) .* (B^T d B) ] A   per m x m output tile,
//
// d the (m+2) x (m+2) input patch of the tile (zero outside the image). Per work item (a block
// of tiles x a block of output channels): the input transform writes V[36][Ci][T], 36 GEMMs
// M[k] = U[k][Co, Ci] * V[k][Ci, T] (kernels/gemm.h, serial), the output transform reads
// M[36][Co][T]. The filter transform U[36][Co][Ci] is computed once per call. The transforms
// are plain loops over the tiles of a tile row (contiguous, so the compiler vectorises them).
// Work items depend on the shape only and each output element is computed by exactly one of
// them in a fixed order: the bits do not depend on the thread count.
//
// The input gradient of a stride-1 3x3 conv is the same conv of dy with the kernel rotated by
// 180 degrees and its channel axes swapped; winograd_conv3x3_backward_input runs it so. The
// weight gradient uses the adjoint transforms (A on dy tiles, G^T back to the filter).
// Internal: one of the algorithms behind kernels/conv2d.h (ConvAlgo::Winograd4 / Winograd2,
// and what ConvAlgo::Auto picks for the large 3x3 convs); callers use conv2d_forward & co.
#pragma once
#include <cstdint>

#include "kernels/conv_shape.h"

namespace comac::kernels {

// 3x3 kernel, stride 1, padding 1 (any N, channels and image size).
bool winograd_applicable(const Conv2dShape& s);

// The input is given as two tensors stacked along the channels, x = [xa; xb] (xa [N, ca, H, W],
// xb [N, Ci - ca, H, W], 0 <= ca < Ci; xa unused when ca = 0; one tensor is ca = 0): a
// decoder's conv of concat(skip, up) without building the concatenation. With a pre-op,
// channels c >= pre.first are read as max(x * scale + shift, 0) (a batch norm + ReLU folded
// into its consumer: its output is never stored). tile_m is 2 or 4.

// y = conv(x, w) + b (b may be null); shapes as kernels/conv2d.h.
void winograd_conv3x3_forward(float* y, const float* xa, const float* xb, int64_t ca, const float* w, const float* b,
                              const Conv2dShape& s, int tile_m, const ConvInputPreop& pre = {});
// dxa += ..., dxb += ... (either may be null): conv^T(dy, w), with respect to the pre-op outputs.
void winograd_conv3x3_backward_input(float* dxa, float* dxb, int64_t ca, const float* dy, const float* w,
                                     const Conv2dShape& s, int tile_m);
// dw += the weight gradient, db += sum of dy per channel (db may be null).
// dU[k][co][ci] = sum over tiles of (A dy_t A^T)[k][co] (B^T x_t B)[k][ci] as 36 GEMMs over
// the tiles, then dw += G^T dU G; partial sums per group of tile blocks are added in group
// order (a fixed order, whatever the thread count).
void winograd_conv3x3_backward_weight(float* dw, float* db, const float* dy, const float* xa, const float* xb,
                                      int64_t ca, const Conv2dShape& s, int tile_m, const ConvInputPreop& pre = {});

// The blocking (exposed so that tests sweep sizes around its edges).
struct WinogradTiling {
  int64_t tiles_h = 1, tiles_w = 1;  // tiles per image
  int64_t tile_block = 1;            // tiles per work item (per GEMM for the weight gradient)
  int64_t co_block = 1;              // output channels per work item
  int64_t groups = 1;                // weight gradient: runs of tile blocks with their own partial
};
WinogradTiling winograd_tiling(const Conv2dShape& s, int tile_m);
WinogradTiling winograd_weight_grad_tiling(const Conv2dShape& s, int tile_m);

}  // namespace comac::kernels
