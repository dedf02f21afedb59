// Inverted dropout as a differentiable op. The mask comes from the caller's Rng (one draw of
// 64 bits per call), so a run is reproducible from its seed.
#pragma once
#include "autograd/var.h"
#include "tensor/random.h"

namespace comac::ag {

// Identity (the same Var, no draw from rng) when !training or p == 0; otherwise each element
// is zeroed with probability p and the rest scaled by 1 / (1 - p). 0 <= p <= 1.
Var dropout(const Var& x, float p, Rng& rng, bool training = true);

}  // namespace comac::ag
