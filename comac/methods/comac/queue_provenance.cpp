#include "comac/methods/comac/queue_provenance.h"

#include "tensor/error.h"

namespace comac::methods {

QueueProvenance::QueueProvenance(int64_t classes, int64_t length)
    : k_(classes), nq_(length), written_(static_cast<size_t>(classes * length), 0),
      source_(static_cast<size_t>(classes * length), 1) {}

void QueueProvenance::write(int64_t k, int64_t head, int64_t m, int64_t frame, bool pseudo_source) {
  COMAC_CHECK(k >= 0 && k < k_ && head >= 0 && head < nq_ && m >= 0 && m <= nq_, "QueueProvenance::write: class ",
              k, ", head ", head, ", ", m, " rows, queues of ", k_, " x ", nq_);
  for (int64_t r = 0, h = head; r < m; ++r, h = h + 1 == nq_ ? 0 : h + 1) {
    written_[static_cast<size_t>(k * nq_ + h)] = frame;
    source_[static_cast<size_t>(k * nq_ + h)] = pseudo_source ? 1 : 0;
  }
}

double QueueProvenance::mean_age(int64_t k, int64_t frame) const {
  double s = 0;
  for (int64_t i = 0; i < nq_; ++i) s += static_cast<double>(frame - written_[static_cast<size_t>(k * nq_ + i)]);
  return s / static_cast<double>(nq_);
}

double QueueProvenance::source_share(int64_t k) const {
  int64_t n = 0;
  for (int64_t i = 0; i < nq_; ++i) n += source_[static_cast<size_t>(k * nq_ + i)];
  return static_cast<double>(n) / static_cast<double>(nq_);
}

}  // namespace comac::methods
