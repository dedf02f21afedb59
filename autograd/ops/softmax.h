// Softmax, log-softmax and the losses built on them, as differentiable ops over logits
// [N, C] (N points, C classes). Stable for logits of any finite magnitude; a NaN logit is
// never masked (it reaches the loss, where the caller's non-finite guard sees it). Targets
// (probabilities, labels, weights) are plain tensors: they take no gradient.
#pragma once
#include "autograd/var.h"
#include "kernels/softmax.h"

namespace comac::ag {

Var softmax(const Var& logits);      // [N, C]
Var log_softmax(const Var& logits);  // [N, C]
// Probabilities of plain logits [N, C], no tape: what the methods score, fuse and threshold
// (kernels::softmax_forward_double_sum).
Tensor softmax_probabilities(const Tensor& logits);

// Cross-entropy against labels [N] (int32), mean over the rows whose label is not
// ignore_index, weighted as torch.nn.functional.cross_entropy: sum w[y] nll / sum w[y].
// weights: [C] or undefined (all 1). Every row ignored: loss 0, gradient 0. -> [1]
Var cross_entropy(const Var& logits, const IntTensor& labels, const Tensor& weights = Tensor(),
                  int32_t ignore_index = kernels::kIgnoreIndex);

// Soft-target cross-entropy -sum_c q log softmax(z), mean over rows (CoTTA). q [N, C]. -> [1]
Var soft_cross_entropy(const Var& logits, const Tensor& q);
Var soft_cross_entropy_rows(const Var& logits, const Tensor& q);  // per row -> [N]

// Entropy of softmax(z) per row -> [N] (EATA weights and filters it), and its mean -> [1] (TENT).
Var entropy(const Var& logits);
Var entropy_mean(const Var& logits);

// KL(p || softmax(z)) with p [N, C] probabilities (a detached target), summed over classes:
// per row -> [N], and mean over rows -> [1] (xMUDA's cross-modal loss).
Var kl_div_rows(const Tensor& p, const Var& logits);
Var kl_div(const Tensor& p, const Var& logits);

}  // namespace comac::ag
