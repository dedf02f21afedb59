#include "autograd/ops/bn_relu.h"

#include <cmath>

#include "autograd/tape.h"
#include "autograd/ops/norm_stats.h"
#include "kernels/bn_relu.h"

namespace comac::ag {

namespace k = comac::kernels;

Var batch_norm_relu(const Var& x, const Var& gamma, const Var& beta, Tensor& running_mean, Tensor& running_var,
                    const BatchNormArgs& args, const Var& residual) {
  COMAC_CHECK(x.defined(), "batch_norm_relu: undefined input");
  COMAC_CHECK(x.dim() == 2 || x.dim() == 4, "batch_norm_relu: input shape ", x.shape().str(),
              ", expected [N, C] or [N, C, H, W]");
  const int64_t C = x.size(1);
  const k::BnDims d{.outer = x.size(0), .channels = C, .inner = x.dim() == 4 ? x.size(2) * x.size(3) : 1};
  if (gamma.defined()) check_shape(gamma.value(), {C}, "batch_norm_relu gamma");
  if (beta.defined()) check_shape(beta.value(), {C}, "batch_norm_relu beta");
  if (residual.defined()) check_shape(residual.value(), x.shape(), "batch_norm_relu residual");
  check_shape(running_mean, {C}, "batch_norm_relu running_mean");
  check_shape(running_var, {C}, "batch_norm_relu running_var");
  const bool batch_stats = normalises_with_batch(args.mode);
  const float* g = gamma.defined() ? gamma.value().data() : nullptr;
  const float* b = beta.defined() ? beta.value().data() : nullptr;
  const float* r = residual.defined() ? residual.value().data() : nullptr;
  Tensor mean = Tensor::empty({C}), invstd = Tensor::empty({C});
  Tensor y = Tensor::empty(x.shape());
  if (batch_stats) {
    COMAC_CHECK(d.count() > 0, "batch_norm_relu: batch statistics of an empty input ", x.shape().str());
    Tensor var = Tensor::empty({C});
    k::bn_relu_forward_batch(y.data(), mean.data(), var.data(), invstd.data(), x.value().data(), r, g, b, args.eps, d);
    if (args.mode == NormMode::Train)
      k::batch_norm_update_running(running_mean.data(), running_var.data(), mean.data(), var.data(), C, d.count(),
                                   args.momentum);
  } else {
    if (args.mode == NormMode::Mix)
      fold_batch_into_running(running_mean, running_var, args, d, x.shape(), "batch_norm_relu",
                              [&](float* m, float* v) { k::bn_relu_stats(m, v, x.value().data(), d); });
    mean.copy_from(running_mean);
    for (int64_t c = 0; c < C; ++c) invstd[c] = 1.0f / std::sqrt(running_var[c] + args.eps);
    k::bn_relu_apply(y.data(), x.value().data(), r, mean.data(), invstd.data(), g, b, d);
  }
  // The backward reads the output's own value for the mask (y > 0) and x for the normalised
  // values; the residual is captured for its gradient only.
  return make_result("batch_norm_relu", std::move(y), needs_grad({&x, &gamma, &beta, &residual}),
                     [x, gamma, beta, res = residual.defined() ? residual : Var(), mean, invstd, d,
                      batch_stats](Node* out) {
                       k::bn_relu_backward(x.requires_grad() ? x.grad_buffer().data() : nullptr,
                                           res.requires_grad() ? res.grad_buffer().data() : nullptr,
                                           gamma.requires_grad() ? gamma.grad_buffer().data() : nullptr,
                                           beta.requires_grad() ? beta.grad_buffer().data() : nullptr,
                                           out->grad.data(), out->value.data(), x.value().data(), mean.data(),
                                           invstd.data(), gamma.defined() ? gamma.value().data() : nullptr, d,
                                           batch_stats);
                     });
}

}  // namespace comac::ag
