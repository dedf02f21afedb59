// Finite-difference gradient check, in the manner of PyTorch's gradcheck and ggml's
// test-backend-ops: the op's output is contracted with a fixed random tensor R, the analytic
// gradient of <f(x), R> comes from backward(f, R), the numeric one from central differences
// of <f(x +- eps e_i), R> accumulated in double. Float32 forward, so the tolerance is stated:
// |analytic - numeric| <= atol + rtol * |numeric| for every element of every checked input.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "autograd/var.h"

namespace comac::ag {

struct GradcheckOptions {
  float eps = 1e-2f;
  double atol = 2e-3, rtol = 2e-2;
  uint64_t seed = 1;
};

struct GradcheckResult {
  bool ok = true;
  double max_abs_error = 0.0;
  int64_t checked = 0;
  std::string worst;  // the worst element: "input 1 [37]: analytic a, numeric n"
};

using VarFunction = std::function<Var(const std::vector<Var>&)>;

// `wrt[i]` says whether input i is checked (default: all).
GradcheckResult gradcheck(const VarFunction& f, const std::vector<Tensor>& inputs, const GradcheckOptions& opt = {},
                          const std::vector<bool>& wrt = {});

}  // namespace comac::ag
