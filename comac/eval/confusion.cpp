#include "comac/eval/confusion.h"

#include <cmath>

#include "tensor/error.h"

namespace comac::eval {

Confusion::Confusion(int classes) : k_(classes), m_(static_cast<size_t>(classes) * classes, 0) {
  COMAC_CHECK(classes >= 0, "Confusion: ", classes, " classes");
}

void Confusion::add(const int32_t* pred, const int32_t* label, int64_t n) {
  for (int64_t i = 0; i < n; ++i) {
    if (label[i] == kIgnore) continue;
    COMAC_CHECK(label[i] >= 0 && label[i] < k_, "Confusion: label[", i, "] = ", label[i], " outside [0, ", k_,
                ") and not the ignore index ", kIgnore);
    COMAC_CHECK(pred[i] >= 0 && pred[i] < k_, "Confusion: prediction[", i, "] = ", pred[i], " outside [0, ", k_,
                ")");
    m_[static_cast<size_t>(label[i]) * k_ + pred[i]]++;
  }
}

void Confusion::merge(const Confusion& o) {
  COMAC_CHECK(o.k_ == k_, "Confusion::merge: ", o.k_, " classes into ", k_);
  for (size_t i = 0; i < m_.size(); ++i) m_[i] += o.m_[i];
}

void Confusion::clear() {
  for (auto& v : m_) v = 0;
}

int64_t Confusion::total() const {
  int64_t s = 0;
  for (auto v : m_) s += v;
  return s;
}

double Confusion::iou(int c) const {
  int64_t tp = at(c, c), fp = 0, fn = 0;
  for (int j = 0; j < k_; ++j) {
    if (j == c) continue;
    fn += at(c, j);
    fp += at(j, c);
  }
  int64_t uni = tp + fp + fn;
  return uni ? static_cast<double>(tp) / static_cast<double>(uni) : NAN;
}

double Confusion::miou(EmptyClass empty) const {
  double s = 0.0;
  int n = 0;
  for (int c = 0; c < k_; ++c) {
    double v = iou(c);
    if (std::isnan(v)) {
      if (empty == EmptyClass::Skip) continue;
      v = 0.0;
    }
    s += v;
    n++;
  }
  return n ? s / n : 0.0;
}

double Confusion::accuracy() const {
  int64_t t = total(), d = 0;
  for (int c = 0; c < k_; ++c) d += at(c, c);
  return t ? static_cast<double>(d) / static_cast<double>(t) : 0.0;
}

void Confusion::set_counts(const std::vector<int64_t>& counts) {
  COMAC_CHECK(counts.size() == m_.size(), "Confusion::set_counts: ", counts.size(), " counts for ", k_, " classes");
  m_ = counts;
}

}  // namespace comac::eval
