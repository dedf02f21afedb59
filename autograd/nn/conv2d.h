// Conv2d (k x k, stride, padding) and ConvTranspose2d (2x2, stride 2) modules with PyTorch's
// default initialisation: kaiming_uniform(a = sqrt(5)), i.e. weights and biases uniform in
// +-1/sqrt(fan_in), where fan_in = weight.size(1) * kh * kw (Ci*k*k for Conv2d; Co*4 for
// ConvTranspose2d, whose weight is [Ci, Co, 2, 2], as in PyTorch).
#pragma once
#include "autograd/nn/batch_norm.h"
#include "autograd/nn/module.h"
#include "tensor/random.h"

namespace comac::ag {

class Conv2d : public Module {
 public:
  Conv2d(int64_t ci, int64_t co, int64_t k, int64_t stride, int64_t pad, bool bias, Rng& rng);
  Var forward(const Var& x);  // [N, ci, H, W] -> [N, co, Ho, Wo]
  // forward(concat(a, b)) without building the concatenation (a, b: [N, ca + cb = ci, H, W]).
  Var forward_concat(const Var& a, const Var& b);
  // forward(concat(skip, relu(bn(x)))) (skip optional) without storing relu(bn(x))
  // (autograd/ops/conv_bn_relu.h); bn's mode and running statistics as bn.forward.
  Var forward_bn_relu_input(BatchNorm& bn, const Var& x, const Var& skip = Var());
  // The same at the given output pixels only ([M, 2] row, col) -> [M, co]; stride 1.
  Var forward_bn_relu_input_at(BatchNorm& bn, const Var& x, const Var& skip, const IntTensor& pixels);
  Parameter weight, bias;     // [co, ci, k, k], [co] (undefined without bias)
  int64_t stride, pad;
};

class ConvTranspose2d : public Module {
 public:
  ConvTranspose2d(int64_t ci, int64_t co, bool bias, Rng& rng);
  Var forward(const Var& x);  // [N, ci, H, W] -> [N, co, 2H, 2W]
  Parameter weight, bias;     // [ci, co, 2, 2], [co]
};

}  // namespace comac::ag
