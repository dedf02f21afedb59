// Dense image convolutions as differentiable ops (NCHW, float32), over kernels/conv2d.h and
// kernels/conv_transpose2d.h. Shape errors are comac::Error with the shapes in the message.
#pragma once
#include <cstdint>

#include "autograd/var.h"

namespace comac::ag {

// x [N, Ci, H, W], w [Co, Ci, Kh, Kw], b [Co] or undefined -> [N, Co, Ho, Wo] with
// Ho = (H + 2 pad - Kh) / stride + 1 (same stride and padding along both axes, dilation 1).
Var conv2d(const Var& x, const Var& w, const Var& b, int64_t stride = 1, int64_t pad = 0);
// conv2d(concat(a, b), w, b) without the concatenated tensor (kernels/conv2d.h ConvInput): a [N, Ca,
// H, W] and b [N, Cb, H, W] stacked along the channels, w [Co, Ca + Cb, Kh, Kw]. The same
// values and gradients; the training step keeps a and b (which it keeps anyway) instead of
// their copy.
Var conv2d_concat(const Var& a, const Var& b, const Var& w, const Var& bias, int64_t stride = 1, int64_t pad = 0);
// Transposed conv, kernel 2x2, stride 2: x [N, Ci, H, W], w [Ci, Co, 2, 2] (PyTorch's layout),
// b [Co] or undefined -> [N, Co, 2H, 2W].
Var conv_transpose2d(const Var& x, const Var& w, const Var& b);

}  // namespace comac::ag
