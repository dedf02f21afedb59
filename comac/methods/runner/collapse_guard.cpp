#include "comac/methods/runner/collapse_guard.h"

#include <algorithm>
#include <cmath>

namespace comac::methods {

ClassSpread class_spread(const FrameResult& fr) {
  ClassSpread c;
  const Tensor& a = fr.prob2d.defined() ? fr.prob2d : fr.prob3d;
  if (!a.defined() || a.dim() != 2 || a.size(0) == 0) return c;
  const int64_t n = a.size(0), K = a.size(1);
  int64_t hist[64] = {0};
  if (K > 64) return c;
  for (int64_t i = 0; i < n; ++i) {
    int64_t best = 0;
    float bv = -1;
    for (int64_t k = 0; k < K; ++k) {
      float v = a[i * K + k] + (fr.prob2d.defined() && fr.prob3d.defined() ? fr.prob3d[i * K + k] : 0.0f);
      if (v > bv) bv = v, best = k;
    }
    hist[best]++;
  }
  double h = 0;
  int64_t top = 0;
  for (int64_t k = 0; k < K; ++k) {
    top = std::max(top, hist[k]);
    if (hist[k]) {
      const double p = static_cast<double>(hist[k]) / n;
      h -= p * std::log(p);
    }
  }
  c.points = n;
  c.top = static_cast<double>(top) / n;
  c.entropy = K > 1 ? h / std::log(static_cast<double>(K)) : 0.0;
  return c;
}

int64_t CollapseGuard::collapsed(const ClassSpread& s) {
  if (!on_ || s.points < min_points_) return 0;
  run_ = s.top >= fraction_ ? run_ + 1 : 0;
  if (run_ < frames_) return 0;
  const int64_t run = run_;
  run_ = 0;
  return run;
}

}  // namespace comac::methods
