// Concatenation along dimension 1 (channels of NCHW, columns of rows): the UNet skip
// connections, dense ([N, C1, H, W] + [N, C2, H, W]) and sparse ([N, C1] + [N, C2]).
#pragma once
#include "autograd/var.h"

namespace comac::ag {

// a, b: same rank (2 or 4), equal in every dimension but 1 -> [N, C1 + C2, ...].
Var concat(const Var& a, const Var& b);

}  // namespace comac::ag
