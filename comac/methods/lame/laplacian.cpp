#include "comac/methods/lame/laplacian.h"

#include <algorithm>
#include <cmath>

#include "kernels/softmax.h"
#include "tensor/error.h"
#include "tensor/threads.h"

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
  const int64_t chunks = (n + kRowChunk - 1) / kRowChunk;
  reserve_elements(s.partial, chunks);
  if (!y.defined() || y.shape() != probs.shape()) y = Tensor::empty(probs.shape());
  float* u = s.u.data();
  float* p = s.p.data();
  float* Y = y.data();
  double* part = s.partial.data();
  const float lambda = opt.lambda;
  for (int64_t i = 0; i < n * K; ++i) {
    u[i] = -std::log(probs[i] + 1e-10f);
    p[i] = -u[i];
  }
  kernels::softmax_forward(Y, p, n, K);
  double old_e = INFINITY;
  int steps = 0;
  for (int it = 0; it < opt.max_steps; ++it) {
    steps = it + 1;
    w.apply(p, Y, K);
    // Per row: P = lambda W Y; Y = softmax(-U + P); the row's energy terms. Fixed chunks of
    // rows, their partial energies added in chunk order: the same at any thread count.
#pragma omp parallel for num_threads(comac::num_threads()) schedule(static)
    for (int64_t ch = 0; ch < chunks; ++ch) {
      double e = 0.0;
      for (int64_t i = ch * kRowChunk, end = std::min(n, (ch + 1) * kRowChunk); i < end; ++i) {
        float* pr = p + i * K;
        float* yr = Y + i * K;
        const float* ur = u + i * K;
        float m = -INFINITY;
        for (int64_t c = 0; c < K; ++c) {
          pr[c] *= lambda;
          yr[c] = -ur[c] + pr[c];
          m = std::max(m, yr[c]);
        }
        float sum = 0.0f;
        for (int64_t c = 0; c < K; ++c) sum += (yr[c] = std::exp(yr[c] - m));
        const float inv = 1.0f / sum;
        for (int64_t c = 0; c < K; ++c) {
          yr[c] *= inv;
          e += static_cast<double>(ur[c]) * yr[c] - static_cast<double>(lambda) * pr[c] * yr[c] +
               static_cast<double>(yr[c]) * std::log(std::max(yr[c], 1e-20f));
        }
      }
      part[ch] = e;
    }
    double e = 0.0;
    for (int64_t ch = 0; ch < chunks; ++ch) e += part[ch];
    if (it > 1 && std::fabs(e - old_e) <= 1e-8 * std::fabs(old_e)) break;
    old_e = e;
  }
  return steps;
}

}  // namespace comac::methods
