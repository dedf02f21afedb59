// Differentiable ops of the CoMAC method: row L2 normalisation and the class-wise
// contrastive loss (queue features are constants; the gradient reaches the anchors).
#pragma once
#include "autograd/var.h"
#include "kernels/comac/contrastive.h"

namespace comac::ag {

// x [N, F] -> rows of unit L2 norm (eps 1e-12 guards zero rows).
Var l2_normalize(const Var& x);
// anchors [M, F], cls [M] in [0, K), queues [K * Nq, F] -> scalar loss [1].
Var class_contrastive(const Var& anchors, const IntTensor& cls, const Tensor& queues, int64_t classes,
                      const kernels::ContrastiveArgs& args);

}  // namespace comac::ag
