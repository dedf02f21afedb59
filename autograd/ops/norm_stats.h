// The per-channel mean and 1/sqrt(var + eps) a batch norm normalises with: the batch's (its
// statistics from `batch_stats`, folded into the running ones in Train mode) or the running
// statistics (Eval; Mix: after folding the batch's into them). Shared by batch_norm and the conv op that folds BN + ReLU into its input.
#pragma once
#include <cmath>

#include "autograd/ops/norm.h"
#include "kernels/batch_norm.h"
#include "tensor/tensor.h"

namespace comac::ag {

// NormMode::Mix: running <- (1 - momentum) running + momentum batch, before normalising.
template <class BatchStats>
void fold_batch_into_running(Tensor& running_mean, Tensor& running_var, const BatchNormArgs& args,
                             const kernels::BnDims& d, const Shape& x_shape, const char* op, BatchStats batch_stats) {
  COMAC_CHECK(d.count() > 0, op, ": batch statistics of an empty input ", x_shape.str());
  const int64_t C = d.channels;
  Tensor mean = Tensor::empty({C}), var = Tensor::empty({C});
  batch_stats(mean.data(), var.data());
  kernels::batch_norm_update_running(running_mean.data(), running_var.data(), mean.data(), var.data(), C, d.count(),
                                     args.momentum);
}

// batch_stats(mean, var): the batch's biased mean and variance per channel.
template <class BatchStats>
void norm_mean_invstd(Tensor& mean, Tensor& invstd, Tensor& running_mean, Tensor& running_var,
                      const BatchNormArgs& args, const kernels::BnDims& d, const Shape& x_shape, const char* op,
                      BatchStats batch_stats) {
  const int64_t C = d.channels;
  if (args.mode == NormMode::Mix) fold_batch_into_running(running_mean, running_var, args, d, x_shape, op, batch_stats);
  if (normalises_with_batch(args.mode)) {
    COMAC_CHECK(d.count() > 0, op, ": batch statistics of an empty input ", x_shape.str());
    Tensor var = Tensor::empty({C});
    batch_stats(mean.data(), var.data());
    for (int64_t c = 0; c < C; ++c) invstd[c] = 1.0f / std::sqrt(var[c] + args.eps);
    if (args.mode == NormMode::Train)
      kernels::batch_norm_update_running(running_mean.data(), running_var.data(), mean.data(), var.data(), C,
                                         d.count(), args.momentum);
  } else {
    mean.copy_from(running_mean);
    for (int64_t c = 0; c < C; ++c) invstd[c] = 1.0f / std::sqrt(running_var[c] + args.eps);
  }
}

}  // namespace comac::ag
