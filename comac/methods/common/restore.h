// CoTTA's stochastic restore: after each update, every element of every trainable parameter
// goes back to its source value with probability p (MMTTA-rs uses it too).
#pragma once
#include "autograd/nn/module.h"
#include "comac/models/source_model.h"
#include "tensor/random.h"

namespace comac::methods {

// model and source: same architecture. Only parameters that take gradients are touched.
// Returns how many elements were restored.
int64_t stochastic_restore(ag::Module& model, const ag::Module& source, float p, Rng& rng);
// Both networks of a model (2D first, then 3D).
int64_t stochastic_restore(models::SourceModel& model, const models::SourceModel& source, float p, Rng& rng);

}  // namespace comac::methods
