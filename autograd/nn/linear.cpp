#include "autograd/nn/linear.h"

#include <cmath>

#include "autograd/ops/basic.h"

namespace comac::ag {

Linear::Linear(int64_t in, int64_t out, Rng& rng, bool has_bias) {
  const float bound = 1.0f / std::sqrt(static_cast<float>(in));
  Tensor w = Tensor::empty({out, in});
  for (int64_t i = 0; i < w.numel(); ++i) w[i] = rng.uniform(-bound, bound);
  weight.init(w, ParamKind::Weight);
  register_parameter("weight", &weight);
  if (has_bias) {
    Tensor b = Tensor::empty({out});
    for (int64_t i = 0; i < out; ++i) b[i] = rng.uniform(-bound, bound);
    bias.init(b, ParamKind::Bias);
    register_parameter("bias", &bias);
  }
}

Var Linear::forward(const Var& x) { return linear(x, weight.var(), bias.defined() ? bias.var() : Var()); }

}  // namespace comac::ag
