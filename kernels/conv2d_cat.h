// conv2d of the channel concatenation of two tensors, x = [xa; xb] (xa [N, ca, H, W],
// xb [N, Ci - ca, H, W], 0 <= ca < Ci; xa unused when ca = 0), without keeping the
// concatenation: the UNet decoder's conv(concat(skip, up)), whose concatenated input would
// otherwise be the largest tensor the training step keeps for backward. Shapes and semantics
// as conv2d.h with s.Ci = ca + cb. An input pre-op (conv2d.h) folds a batch norm + ReLU of
// the channels c >= pre.first into the conv; the input gradient is then with respect to the
// pre-op outputs.
//
// Winograd shapes read (and write the input gradient of) the two parts in place; the others
// build the concatenation in arena scratch for the duration of the call (forward, and again
// in the backward), then run the plain kernels.
#pragma once
#include <cstdint>

#include "kernels/conv2d.h"

namespace comac::kernels {

void conv2d_forward_cat(float* y, const float* xa, const float* xb, int64_t ca, const float* w, const float* b,
                        const Conv2dShape& s, const ConvInputPreop& pre = {});
// dxa += ..., dxb += ... (either may be null).
void conv2d_backward_input_cat(float* dxa, float* dxb, int64_t ca, const float* dy, const float* w,
                               const Conv2dShape& s);
void conv2d_backward_weight_cat(float* dw, float* db, const float* dy, const float* xa, const float* xb, int64_t ca,
                                const Conv2dShape& s, const ConvInputPreop& pre = {});

}  // namespace comac::kernels
