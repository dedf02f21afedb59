#include "autograd/nn/batch_norm.h"

#include "autograd/ops/bn_relu.h"

namespace comac::ag {

BatchNorm::BatchNorm(int64_t channels, float eps_, float momentum_) : eps(eps_), momentum(momentum_) {
  gamma.init(Tensor::full({channels}, 1.0f), ParamKind::NormAffine);
  beta.init(Tensor::zeros({channels}), ParamKind::NormAffine);
  running_mean = Tensor::zeros({channels});
  running_var = Tensor::full({channels}, 1.0f);
  register_parameter("weight", &gamma);
  register_parameter("bias", &beta);
  register_buffer("running_mean", &running_mean);
  register_buffer("running_var", &running_var);
}

BatchNormArgs BatchNorm::args() const {
  return {.mode = norm_mode(), .momentum = norm_mode() == NormMode::Mix ? mix_momentum() : momentum, .eps = eps};
}

Var BatchNorm::forward(const Var& x) { return batch_norm(x, gamma.var(), beta.var(), running_mean, running_var, args()); }

Var BatchNorm::forward_relu(const Var& x, const Var& residual) {
  return batch_norm_relu(x, gamma.var(), beta.var(), running_mean, running_var, args(), residual);
}

}  // namespace comac::ag
