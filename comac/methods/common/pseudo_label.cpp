#include "comac/methods/common/pseudo_label.h"

#include <algorithm>
#include <cmath>

#include "comac/eval/segment_eval.h"
#include "kernels/softmax.h"

namespace comac::methods {

Tensor cross_modal_mean(const Tensor& p2d, const Tensor& p3d) {
  if (!p2d.defined()) return p3d;
  check_shape(p2d, p3d.shape(), "cross_modal_mean 2D probabilities");
  Tensor q = Tensor::empty(p3d.shape());
  for (int64_t i = 0; i < q.numel(); ++i) q[i] = 0.5f * p2d[i] + 0.5f * p3d[i];
  return q;
}

IntTensor median_filtered_labels(const Tensor& probs, double cap) {
  check_ndim(probs, 2, "median_filtered_labels probabilities");
  const int64_t n = probs.size(0), C = probs.size(1);
  IntTensor y = eval::argmax_rows(probs);
  Tensor conf = Tensor::empty({n});
  for (int64_t i = 0; i < n; ++i) conf[i] = probs[i * C + y[i]];
  // Points grouped by predicted class (counting sort), then each group's lower median.
  // A point with a NaN confidence (a broken prediction) gets no label and no say in a median.
  IntTensor start = IntTensor::zeros({C + 1}), order = IntTensor::empty({n});
  for (int64_t i = 0; i < n; ++i) {
    if (std::isnan(conf[i])) y[i] = kernels::kIgnoreIndex;
    else start[y[i] + 1]++;
  }
  for (int64_t c = 0; c < C; ++c) start[c + 1] += start[c];
  IntTensor fill = start.clone();
  for (int64_t i = 0; i < n; ++i)
    if (y[i] != kernels::kIgnoreIndex) order[fill[y[i]]++] = static_cast<int32_t>(i);
  Tensor vals = Tensor::empty({n});
  for (int64_t c = 0; c < C; ++c) {
    const int64_t b = start[c], e = start[c + 1];
    if (b == e) continue;
    for (int64_t j = b; j < e; ++j) vals[j] = conf[order[j]];
    float* v = vals.data();
    std::nth_element(v + b, v + b + (e - b - 1) / 2, v + e);
    const float thr = std::min(v[b + (e - b - 1) / 2], static_cast<float>(cap));
    for (int64_t j = b; j < e; ++j)
      if (conf[order[j]] < thr) y[order[j]] = kernels::kIgnoreIndex;
  }
  return y;
}

}  // namespace comac::methods
