// BatchNorm over channel 1 of [N, C] or [N, C, H, W], with affine gamma/beta (NormAffine
// parameters) and running statistics (buffers). The module's NormMode picks the statistics.
#pragma once
#include "autograd/nn/module.h"
#include "autograd/ops/norm.h"

namespace comac::ag {

class BatchNorm : public Module {
 public:
  explicit BatchNorm(int64_t channels, float eps = 1e-5f, float momentum = 0.1f);
  Var forward(const Var& x);
  // relu(forward(x) + residual) as one fused op (autograd/ops/bn_relu.h); residual optional.
  Var forward_relu(const Var& x, const Var& residual = Var());
  // The op arguments of the module's mode (under Mix, its mix momentum).
  BatchNormArgs args() const;
  Parameter gamma, beta;
  Tensor running_mean, running_var;
  float eps, momentum;
};

}  // namespace comac::ag
