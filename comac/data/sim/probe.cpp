#include "comac/data/sim/probe.h"

#include <cmath>

namespace comac::data::sim {

ProbeMeasures probe(const Frame& f) {
  ProbeMeasures m;
  if (f.image.defined()) {
    const int64_t H = f.image.size(1), W = f.image.size(2), HW = H * W;
    const float* p = f.image.data();
    auto luma = [&](int64_t i) { return 0.299 * p[i] + 0.587 * p[HW + i] + 0.114 * p[2 * HW + i]; };
    double s = 0, s2 = 0, e = 0;
    for (int64_t r = 0; r < H; ++r)
      for (int64_t c = 0; c < W; ++c) {
        double y = luma(r * W + c);
        s += y;
        s2 += y * y;
        if (c + 1 < W) e += std::fabs(luma(r * W + c + 1) - y);
        if (r + 1 < H) e += std::fabs(luma((r + 1) * W + c) - y);
      }
    m.mean_luma = s / HW;
    m.contrast = std::sqrt(std::max(0.0, s2 / HW - m.mean_luma * m.mean_luma));
    m.edge_energy = e / HW;
  }
  m.points = f.num_points();
  if (f.labels.defined())
    for (int64_t i = 0; i < m.points; ++i) m.labelled_points += f.labels[i] >= 0;
  return m;
}

}  // namespace comac::data::sim
