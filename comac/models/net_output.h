#pragma once
#include "autograd/var.h"

namespace comac::models {

// What a modality's network gives for the N points of a frame.
struct NetOutput {
  ag::Var features;  // [N, F]: z, the extractor's point features (not normalised)
  ag::Var logits;    // [N, C]: the classifier on z
  ag::Var logits2;   // [N, C]: xMUDA's second head (cross-modal imitation), when configured
};

}  // namespace comac::models
