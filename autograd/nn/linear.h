// Linear(in -> out) with PyTorch's default initialisation (uniform +-1/sqrt(in)).
#pragma once
#include "autograd/nn/module.h"
#include "tensor/random.h"

namespace comac::ag {

class Linear : public Module {
 public:
  Linear(int64_t in, int64_t out, Rng& rng, bool bias = true);
  Var forward(const Var& x);
  Parameter weight, bias;
};

}  // namespace comac::ag
