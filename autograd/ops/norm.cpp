#include "autograd/ops/norm.h"

#include <cmath>

#include "autograd/ops/norm_stats.h"
#include "autograd/tape.h"
#include "kernels/batch_norm.h"

namespace comac::ag {

namespace k = comac::kernels;

Var batch_norm(const Var& x, const Var& gamma, const Var& beta, Tensor& running_mean, Tensor& running_var,
               const BatchNormArgs& args) {
  COMAC_CHECK(x.dim() == 2 || x.dim() == 4, "batch_norm: input shape ", x.shape().str(),
              ", expected [N, C] or [N, C, H, W]");
  const int64_t C = x.size(1);
  k::BnDims d{.outer = x.size(0), .channels = C, .inner = x.dim() == 4 ? x.size(2) * x.size(3) : 1};
  if (gamma.defined()) check_shape(gamma.value(), {C}, "batch_norm gamma");
  if (beta.defined()) check_shape(beta.value(), {C}, "batch_norm beta");
  check_shape(running_mean, {C}, "batch_norm running_mean");
  check_shape(running_var, {C}, "batch_norm running_var");
  const bool batch_stats = normalises_with_batch(args.mode);
  Tensor mean = Tensor::empty({C}), invstd = Tensor::empty({C});
  norm_mean_invstd(mean, invstd, running_mean, running_var, args, d, x.shape(), "batch_norm",
                   [&](float* m, float* v) { k::batch_norm_stats(m, v, x.value().data(), d); });
  Tensor y = Tensor::empty(x.shape());
  k::batch_norm_apply(y.data(), x.value().data(), mean.data(), invstd.data(),
                      gamma.defined() ? gamma.value().data() : nullptr, beta.defined() ? beta.value().data() : nullptr,
                      d);
  return make_result("batch_norm", std::move(y), needs_grad({&x, &gamma, &beta}),
                     [x, gamma, beta, mean, invstd, d, batch_stats](Node* out) {
                       k::batch_norm_backward(x.requires_grad() ? x.grad_buffer().data() : nullptr,
                                              gamma.requires_grad() ? gamma.grad_buffer().data() : nullptr,
                                              beta.requires_grad() ? beta.grad_buffer().data() : nullptr,
                                              out->grad.data(), x.value().data(), mean.data(), invstd.data(),
                                              gamma.defined() ? gamma.value().data() : nullptr, d, batch_stats);
                     });
}

Var relu(const Var& x) {
  Tensor y = Tensor::empty(x.shape());
  k::relu_forward(y.data(), x.value().data(), y.numel());
  bool rg = needs_grad({&x});
  // The backward reads the output's own value (y > 0), so it keeps no extra tensor.
  return make_result("relu", std::move(y), rg, [x](Node* out) {
    k::relu_backward(x.grad_buffer().data(), out->grad.data(), out->value.data(), out->value.numel());
  });
}

}  // namespace comac::ag
