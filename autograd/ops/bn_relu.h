// relu(batch_norm(x) + residual) as one differentiable op (kernels/bn_relu.h): the conv-BN-ReLU
// and BN-add-ReLU steps of ResNet blocks without the intermediate tensors (one output instead
// of two or three: less memory kept for backward, fewer passes over it).
#pragma once
#include "autograd/ops/norm.h"

namespace comac::ag {

// x: [N, C] or [N, C, H, W]; residual: undefined, or x's shape; gamma, beta, running
// statistics and modes as batch_norm.
Var batch_norm_relu(const Var& x, const Var& gamma, const Var& beta, Tensor& running_mean, Tensor& running_var,
                    const BatchNormArgs& args, const Var& residual = Var());

}  // namespace comac::ag
