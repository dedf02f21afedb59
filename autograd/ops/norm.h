// Batch norm and ReLU as differentiable ops.
#pragma once
#include "autograd/nn/module.h"
#include "autograd/var.h"

namespace comac::ag {

struct BatchNormArgs {
  NormMode mode = NormMode::Train;
  float momentum = 0.1f;  // weight of the batch in the running update (PyTorch convention)
  float eps = 1e-5f;
};

// x: [N, C] (rows) or [N, C, H, W]; gamma, beta: [C] (either may be undefined);
// running_mean / running_var: [C], read in Eval mode, updated in Train mode.
Var batch_norm(const Var& x, const Var& gamma, const Var& beta, Tensor& running_mean, Tensor& running_var,
               const BatchNormArgs& args);
Var relu(const Var& x);

}  // namespace comac::ag
