// Plain conv2d references (ConvAlgo::Reference of kernels/conv2d.h for whole-map outputs):
// direct loops, double accumulation, one whole input tensor. The oracle the fast algorithms
// are tested against. Internal: callers use conv2d_forward & co.
#pragma once

#include "kernels/conv_shape.h"

namespace comac::kernels {

// y = conv(x, w) + b (overwrites y; b may be null)
void conv2d_forward_reference(float* y, const float* x, const float* w, const float* b, const Conv2dShape& s);
// dx += conv^T(dy, w), gathered per input pixel (an independent formulation from the scatter)
void conv2d_backward_input_reference(float* dx, const float* dy, const float* w, const Conv2dShape& s);
// dw += dy (x) x, db += sum of dy over n, oh, ow (db may be null)
void conv2d_backward_weight_reference(float* dw, float* db, const float* dy, const float* x, const Conv2dShape& s);

}  // namespace comac::kernels
