#include "comac/methods/lame/laplacian.h"

#include <algorithm>
#include <cmath>

#include "kernels/softmax.h"
#include "tensor/error.h"

namespace comac::methods {

int lame_solve(Tensor& y, const Tensor& probs, Affinity& w, const LameOptions& opt, LameScratch& s) {
  check_ndim(probs, 2, "lame_solve probabilities");
  const int64_t n = probs.size(0), K = probs.size(1);
  COMAC_CHECK(w.size() == n, "lame_solve: the affinity is over ", w.size(), " points, the probabilities over ", n);
  COMAC_CHECK(opt.max_steps >= 1, "lame_solve: max_steps ", opt.max_steps, " must be >= 1");
  if (!s.u.defined() || s.u.shape() != probs.shape()) {
    s.u = Tensor::empty(probs.shape());
    s.p = Tensor::empty(probs.shape());
  }
  if (!y.defined() || y.shape() != probs.shape()) y = Tensor::empty(probs.shape());
  float* u = s.u.data();
  float* p = s.p.data();
  float* Y = y.data();
  const int64_t m = n * K;
  for (int64_t i = 0; i < m; ++i) u[i] = -std::log(probs[i] + 1e-10f);
  for (int64_t i = 0; i < m; ++i) p[i] = -u[i];
  kernels::softmax_forward(Y, p, n, K);
  double old_e = INFINITY;
  int steps = 0;
  for (int it = 0; it < opt.max_steps; ++it) {
    steps = it + 1;
    w.apply(p, Y, K);
    for (int64_t i = 0; i < m; ++i) p[i] *= opt.lambda;  // P = lambda W Y
    // Y = softmax(-U + P), with the exponent built in Y's buffer first.
    for (int64_t i = 0; i < m; ++i) Y[i] = -u[i] + p[i];
    kernels::softmax_forward(Y, Y, n, K);
    double e = 0.0;
    for (int64_t i = 0; i < m; ++i)
      e += static_cast<double>(u[i]) * Y[i] - static_cast<double>(opt.lambda) * p[i] * Y[i] +
           static_cast<double>(Y[i]) * std::log(std::max(Y[i], 1e-20f));
    if (it > 1 && std::fabs(e - old_e) <= 1e-8 * std::fabs(old_e)) break;
    old_e = e;
  }
  return steps;
}

}  // namespace comac::methods
