#include "comac/methods/latte/latte_window.h"

#include <algorithm>
#include <bit>

#include "comac/methods/common/state_io.h"
#include "tensor/error.h"

namespace comac::methods {

void LatteWindow::begin(const data::Frame& f) {
  if (f.sequence != sequence_) past_.clear();
  sequence_ = f.sequence;
}

void LatteWindow::push(const data::Frame& f, const Tensor& prob2d, const Tensor& prob3d) {
  if (size_ <= 1 || !prob2d.defined()) return;
  past_.push_back({f.points, f.pose, prob2d, prob3d});
  while (static_cast<int64_t>(past_.size()) > size_ - 1) past_.pop_front();
}

// The poses as the bits of their doubles (a checkpoint holds float32 and int64 tensors): the
// resumed window moves its points exactly as the uninterrupted one.
void LatteWindow::save(ag::Checkpoint& ck, const std::string& prefix) const {
  put_counters(ck, prefix + ".frames", {static_cast<int64_t>(past_.size())});
  ck.set_meta(prefix + ".sequence", sequence_);
  for (size_t i = 0; i < past_.size(); ++i) {
    const std::string p = prefix + "." + std::to_string(i);
    const WindowFrame& w = past_[i];
    ck.put(p + ".points", w.points);
    ck.put(p + ".prob2d", w.prob2d);
    ck.put(p + ".prob3d", w.prob3d);
    LongTensor pose = LongTensor::empty({16});
    for (int j = 0; j < 16; ++j) pose[j] = std::bit_cast<int64_t>(w.pose[j]);
    ck.put_long(p + ".pose", pose);
  }
}

void LatteWindow::load(const ag::Checkpoint& ck, const std::string& prefix) {
  const int64_t n = load_counters(ck, prefix + ".frames", 1)[0];
  COMAC_CHECK(n >= 0 && n <= std::max<int64_t>(size_ - 1, 0), "state ", ck.source(), ": Latte window of ", n,
              " past frames, but this window holds at most ", size_ - 1);
  sequence_ = ck.meta(prefix + ".sequence");
  past_.clear();
  for (int64_t i = 0; i < n; ++i) {
    const std::string p = prefix + "." + std::to_string(i);
    WindowFrame w;
    w.points = ck.get(p + ".points").clone();
    COMAC_CHECK(w.points.dim() == 2 && w.points.size(1) == 4, "state ", ck.source(), ": ", p, ".points has shape ",
                w.points.shape().str(), ", expected [n, 4]");
    w.prob3d = ck.get(p + ".prob3d").clone();
    COMAC_CHECK(w.prob3d.dim() == 2 && w.prob3d.size(0) == w.points.size(0), "state ", ck.source(), ": ", p,
                ".prob3d has shape ", w.prob3d.shape().str(), " for ", w.points.size(0), " points");
    w.prob2d = ck.get(p + ".prob2d", w.prob3d.shape()).clone();
    const LongTensor& pose = ck.get_long(p + ".pose");
    COMAC_CHECK(pose.numel() == 16, "state ", ck.source(), ": ", p, ".pose holds ", pose.numel(), " values, expected 16");
    for (int j = 0; j < 16; ++j) w.pose[j] = std::bit_cast<double>(pose[j]);
    past_.push_back(std::move(w));
  }
}

}  // namespace comac::methods
