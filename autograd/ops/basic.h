// Basic differentiable ops: elementwise arithmetic, reductions, matmul, linear.
#pragma once
#include "autograd/var.h"

namespace comac::ag {

Var add(const Var& a, const Var& b);     // same shapes
Var sub(const Var& a, const Var& b);     // same shapes
Var mul(const Var& a, const Var& b);     // same shapes
Var scale(const Var& a, float s);        // s * a
Var add_scaled(const Var& a, const Var& b, float s);  // a + s * b
Var sum(const Var& a);                   // all elements -> [1]
Var mean(const Var& a);                  // all elements -> [1]
// x [N, in] (any leading shape flattened to rows), w [out, in], b [out] or undefined -> [N, out]
Var linear(const Var& x, const Var& w, const Var& b);
// a [M, K] * b [K, N] -> [M, N]
Var matmul(const Var& a, const Var& b);
// Rows of x [N, C] picked by index [M] (int32, in range; -1 gives a zero row) -> [M, C].
Var gather_rows(const Var& x, const IntTensor& index);

}  // namespace comac::ag
