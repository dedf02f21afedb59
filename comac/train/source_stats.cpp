#include "comac/train/source_stats.h"

#include <cmath>

#include "autograd/tape.h"

namespace comac::train {

ClassStatsAccumulator::ClassStatsAccumulator(int64_t classes, int64_t dim)
    : k_(classes), f_(dim), sum_(classes * dim, 0.0), sq_(classes * dim, 0.0), count_(classes, 0) {}

void ClassStatsAccumulator::add(const Tensor& features, const IntTensor& labels) {
  check_shape(features, {labels.numel(), f_}, "source statistics features");
  for (int64_t i = 0; i < labels.numel(); ++i) {
    const int32_t c = labels[i];
    if (c < 0) continue;
    COMAC_CHECK(c < k_, "source statistics: label ", c, " of point ", i, " outside [0, ", k_, ")");
    const float* z = features.data() + i * f_;
    double n2 = 0.0;
    for (int64_t j = 0; j < f_; ++j) n2 += static_cast<double>(z[j]) * z[j];
    const double inv = 1.0 / std::max(std::sqrt(n2), 1e-12);
    for (int64_t j = 0; j < f_; ++j) {
      const double v = z[j] * inv;
      sum_[c * f_ + j] += v;
      sq_[c * f_ + j] += v * v;
    }
    count_[c]++;
  }
}

models::ClassStats ClassStatsAccumulator::finish() const {
  models::ClassStats s;
  s.mean = Tensor::zeros({k_, f_});
  s.stddev = Tensor::zeros({k_, f_});
  s.count = LongTensor::zeros({k_});
  for (int64_t c = 0; c < k_; ++c) {
    s.count[c] = count_[c];
    if (!count_[c]) continue;
    for (int64_t j = 0; j < f_; ++j) {
      const double m = sum_[c * f_ + j] / count_[c];
      s.mean[c * f_ + j] = static_cast<float>(m);
      s.stddev[c * f_ + j] = static_cast<float>(std::sqrt(std::max(0.0, sq_[c * f_ + j] / count_[c] - m * m)));
    }
  }
  return s;
}

void compute_source_stats(models::SourceModel& model, data::Stream& frames) {
  ag::NoGradGuard ng;
  model.net2d->set_norm_mode(ag::NormMode::Eval);
  model.net3d->set_norm_mode(ag::NormMode::Eval);
  model.net2d->set_training(false);
  model.net3d->set_training(false);
  const int64_t K = model.preset.net2d.classes;
  ClassStatsAccumulator a2(K, model.net2d->feature_dim()), a3(K, model.net3d->feature_dim());
  data::Frame f;
  while (frames.next(f)) {
    if (f.num_points() == 0) continue;
    if (f.image.defined()) a2.add(model.net2d->forward(f.image, f.pixels).features.value(), f.labels);
    a3.add(model.net3d->forward(f.points).features.value(), f.labels);
  }
  model.stats2d = a2.finish();
  model.stats3d = a3.finish();
}

}  // namespace comac::train
