// Direct 2-D convolution for few input channels (the 2D net's stem: 3 -> 16 channels, 7 x 7,
// stride 1 at full resolution), forward only: ConvAlgo::Direct of kernels/conv2d.h.
//
// With Ci * Kh * Kw = 147 columns and one output row a band, im2col + GEMM ran one small GEMM
// per row (16 x 147 x 240), re-packing the weights each time, at ~60% of the GEMM's rate. Here
// each output tile [CB channels x P pixels] stays in registers over all Ci * Kh * Kw taps: per
// tap one load of P input pixels and CB multiply-adds with a broadcast weight. P and CB follow
// the vector width the build targets (AVX-512: 48 x 8; AVX2: 24 x 4; otherwise 8 x 4). The
// input is copied once into a zero-padded buffer, so no tap tests a bound.
//
// x [N, Ci, H, W], w [Co, Ci, Kh, Kw], b [Co] (may be null), y [N, Co, Ho, Wo]; stride 1,
// any padding. Each output is one chain of multiply-adds in tap order (ci, ky, kx) from the
// bias: the same bits at any thread count.
#pragma once
#include <cstdint>

#include "kernels/conv_shape.h"

namespace comac::kernels {

constexpr int64_t kDirectMaxChannels = 4;  // input channels the direct kernel takes

// Whether the direct kernel applies: stride 1 and at most kDirectMaxChannels input channels.
bool conv2d_direct_applicable(const Conv2dShape& s);

void conv2d_forward_direct(float* y, const float* x, const float* w, const float* b, const Conv2dShape& s);

}  // namespace comac::kernels
