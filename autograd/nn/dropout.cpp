#include "autograd/nn/dropout.h"

namespace comac::ag {

Dropout::Dropout(float p_, uint64_t seed) : p(p_), rng(seed) {
  COMAC_CHECK(p >= 0.0f && p <= 1.0f, "Dropout: probability ", p, " outside [0, 1]");
}

}  // namespace comac::ag
