#include "comac/methods/eata/eata_filters.h"

#include <algorithm>
#include <cmath>

namespace comac::methods {

void eata_select(EataSelection& out, const float* entropy, const float* probs, int64_t n, int64_t C,
                 const float* m_prev, const EataFilterArgs& args) {
  double m_norm = 0.0;
  if (m_prev) {
    for (int64_t c = 0; c < C; ++c) m_norm += static_cast<double>(m_prev[c]) * m_prev[c];
    m_norm = std::sqrt(m_norm);
  }
  int64_t count = 0, reliable = 0;
  IntTensor idx = IntTensor::empty({n});
  for (int64_t i = 0; i < n; ++i) {
    if (!(entropy[i] < args.e0)) continue;  // a NaN entropy is not reliable
    reliable++;
    if (m_prev) {
      double dot = 0.0, pn = 0.0;
      for (int64_t c = 0; c < C; ++c) {
        dot += static_cast<double>(m_prev[c]) * probs[i * C + c];
        pn += static_cast<double>(probs[i * C + c]) * probs[i * C + c];
      }
      const double cos = dot / std::max(m_norm * std::sqrt(pn), 1e-8);
      if (!(std::fabs(cos) < args.epsilon)) continue;
    }
    idx[count++] = static_cast<int32_t>(i);
  }
  out.reliable = reliable;
  out.index = IntTensor::empty({count});
  out.weight = Tensor::empty({count});
  for (int64_t j = 0; j < count; ++j) {
    out.index[j] = idx[j];
    out.weight[j] = static_cast<float>(std::exp(args.e0 - static_cast<double>(entropy[idx[j]])));
  }
}

void eata_update_mean(Tensor& m, const float* probs, const IntTensor& sel, int64_t C) {
  const int64_t k = sel.numel();
  if (k == 0) return;
  Tensor mean = Tensor::zeros({C});
  for (int64_t j = 0; j < k; ++j)
    for (int64_t c = 0; c < C; ++c) mean[c] += probs[static_cast<int64_t>(sel[j]) * C + c];
  for (int64_t c = 0; c < C; ++c) mean[c] /= static_cast<float>(k);
  if (!m.defined()) {
    m = mean;
    return;
  }
  for (int64_t c = 0; c < C; ++c) m[c] = 0.9f * m[c] + 0.1f * mean[c];
}

}  // namespace comac::methods
