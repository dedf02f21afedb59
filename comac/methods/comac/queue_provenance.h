// Where each slot of CoMAC's class queues came from, for the diagnostics (never for the
// method): the frame it was written at and whether it holds a pseudo-source feature (the
// bank's initial fill or a restore draw) or a target one. Mirrors ClassQueues' FIFO writes:
// m rows into class k go to the slots from its head on, wrapping.
#pragma once
#include <cstdint>
#include <vector>

namespace comac::methods {

class QueueProvenance {
 public:
  QueueProvenance() = default;
  QueueProvenance(int64_t classes, int64_t length);
  // m rows written into class k starting at slot `head` (the queue's head before the write).
  void write(int64_t k, int64_t head, int64_t m, int64_t frame, bool pseudo_source);
  // Class k at `frame`: the mean age of its slots in frames, and the share holding pseudo-source.
  double mean_age(int64_t k, int64_t frame) const;
  double source_share(int64_t k) const;
  int64_t classes() const { return k_; }

 private:
  int64_t k_ = 0, nq_ = 0;
  std::vector<int64_t> written_;  // [K * Nq] frame of the write (0: the initial fill)
  std::vector<uint8_t> source_;   // [K * Nq] 1: pseudo-source
};

}  // namespace comac::methods
