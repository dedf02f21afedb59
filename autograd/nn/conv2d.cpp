#include "autograd/nn/conv2d.h"

#include <cmath>

#include "autograd/ops/conv.h"
#include "autograd/ops/conv_bn_relu.h"

namespace comac::ag {

namespace {
Tensor uniform(const Shape& s, float bound, Rng& rng) {
  Tensor t = Tensor::empty(s);
  for (int64_t i = 0; i < t.numel(); ++i) t[i] = rng.uniform(-bound, bound);
  return t;
}
// Weight then (optionally) bias, both uniform in +-1/sqrt(fan_in).
void init_conv_params(Parameter& weight, Parameter& bias, const Shape& wshape, int64_t fan_in, int64_t co,
                      bool has_bias, Rng& rng) {
  const float bound = 1.0f / std::sqrt(static_cast<float>(fan_in));
  weight.init(uniform(wshape, bound, rng), ParamKind::Weight);
  if (has_bias) bias.init(uniform({co}, bound, rng), ParamKind::Bias);
}
}  // namespace

Conv2d::Conv2d(int64_t ci, int64_t co, int64_t k, int64_t stride_, int64_t pad_, bool has_bias, Rng& rng)
    : stride(stride_), pad(pad_) {
  COMAC_CHECK(ci >= 1 && co >= 1 && k >= 1 && stride >= 1 && pad >= 0, "Conv2d(", ci, " -> ", co, ", k ", k,
              ", stride ", stride, ", pad ", pad, "): sizes and stride must be positive, padding non-negative");
  init_conv_params(weight, bias, {co, ci, k, k}, ci * k * k, co, has_bias, rng);
  register_parameter("weight", &weight);
  if (has_bias) register_parameter("bias", &bias);
}

Var Conv2d::forward(const Var& x) { return conv2d(x, weight.var(), bias.defined() ? bias.var() : Var(), stride, pad); }
Var Conv2d::forward_concat(const Var& a, const Var& b) {
  return conv2d_concat(a, b, weight.var(), bias.defined() ? bias.var() : Var(), stride, pad);
}
Var Conv2d::forward_bn_relu_input(BatchNorm& bn, const Var& x, const Var& skip) {
  return conv2d_bn_relu_input(skip, x, bn.gamma.var(), bn.beta.var(), bn.running_mean, bn.running_var,
                              bn.args(), weight.var(),
                              bias.defined() ? bias.var() : Var(), stride, pad);
}

Var Conv2d::forward_bn_relu_input_at(BatchNorm& bn, const Var& x, const Var& skip, const IntTensor& pixels) {
  COMAC_CHECK(stride == 1, "Conv2d::forward_bn_relu_input_at: stride ", stride, ", only stride 1 reads out at pixels");
  return conv2d_bn_relu_input_at(skip, x, bn.gamma.var(), bn.beta.var(), bn.running_mean, bn.running_var,
                                 bn.args(), weight.var(),
                                 bias.defined() ? bias.var() : Var(), pixels, pad);
}

ConvTranspose2d::ConvTranspose2d(int64_t ci, int64_t co, bool has_bias, Rng& rng) {
  COMAC_CHECK(ci >= 1 && co >= 1, "ConvTranspose2d(", ci, " -> ", co, "): channel counts must be positive");
  init_conv_params(weight, bias, {ci, co, 2, 2}, co * 4, co, has_bias, rng);
  register_parameter("weight", &weight);
  if (has_bias) register_parameter("bias", &bias);
}

Var ConvTranspose2d::forward(const Var& x) {
  return conv_transpose2d(x, weight.var(), bias.defined() ? bias.var() : Var());
}

}  // namespace comac::ag
