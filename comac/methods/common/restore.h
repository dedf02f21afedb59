// CoTTA's stochastic restore: after each update, every element of every trainable parameter
// goes back to its source value with probability p (MMTTA-rs uses it too).
#pragma once
#include "autograd/nn/module.h"
#include "tensor/random.h"

namespace comac::methods {

// model and source: same architecture. Only parameters that take gradients are touched.
// Returns how many elements were restored.
int64_t stochastic_restore(ag::Module& model, const ag::Module& source, float p, Rng& rng);

}  // namespace comac::methods
