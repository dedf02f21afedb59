// Max pooling as a differentiable op (NCHW).
#pragma once
#include "autograd/var.h"

namespace comac::ag {

struct MaxPoolArgs {
  int64_t kh = 3, kw = 3, sh = 2, sw = 2, ph = 1, pw = 1;  // ResNet's stem pool by default
  static MaxPoolArgs square(int64_t k, int64_t s, int64_t p) { return {k, k, s, s, p, p}; }
};

// x [N, C, H, W] -> [N, C, (H + 2p - k) / s + 1, (W + 2p - k) / s + 1]; the gradient goes to
// the first max of each window (see kernels/pool.h).
Var max_pool2d(const Var& x, const MaxPoolArgs& args = {});

}  // namespace comac::ag
