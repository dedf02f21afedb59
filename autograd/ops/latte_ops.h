// The differentiable op of the Latte method: the ST-voxel consistency loss over the
// student's softmax (kernels/latte/voxel_kl.h); the window's targets are constants.
#pragma once
#include "autograd/var.h"

namespace comac::ag {

// probs [n, K] (a softmax, with its graph); start [V + 1] / points: the rows of each selected
// voxel (CSR); q [V, K] targets, w [V] weights -> [1].
Var voxel_consistency(const Var& probs, const IntTensor& start, const IntTensor& points, const Tensor& q,
                      const Tensor& w);

}  // namespace comac::ag
