// Dropout(p): active only while the module is in training mode (Module::set_training) and
// p > 0; otherwise the identity. The mask comes from the module's own Rng (seeded at
// construction, state readable for a resumable run) or from one the caller passes.
#pragma once
#include "autograd/nn/module.h"
#include "autograd/ops/dropout.h"
#include "tensor/random.h"

namespace comac::ag {

class Dropout : public Module {
 public:
  explicit Dropout(float p, uint64_t seed = 0xd50b);
  Var forward(const Var& x) { return forward(x, rng); }
  Var forward(const Var& x, Rng& r) const { return dropout(x, p, r, training()); }
  float p;
  Rng rng;
};

}  // namespace comac::ag
