// Class-wise momentum queues (CMQ, paper eq. 11-13): K ring buffers of Nq features of size
// F, each a MoCo FIFO (enqueue m rows: the m oldest are overwritten). The centroid of each
// queue (its mean, used by iMPA at the next step) is kept as a running double sum updated by
// the rows that enter and leave, so it costs O(m F) per enqueue instead of O(Nq F).
// Memory is fixed at construction: K * Nq * F floats plus K * F doubles.
#pragma once
#include <cstdint>
#include <vector>

#include "tensor/random.h"
#include "tensor/tensor.h"

namespace comac::kernels {

class ClassQueues {
 public:
  ClassQueues() = default;
  ClassQueues(int64_t classes, int64_t length, int64_t dim);

  int64_t classes() const { return k_; }
  int64_t length() const { return nq_; }
  int64_t dim() const { return f_; }

  // Fills every queue from a bank [K, Nq, F] (Q_0 = Z_src) and resets the heads.
  void init_from(const Tensor& bank);
  // Enqueues m rows [m, F] into queue k (m <= Nq).
  void enqueue(int64_t k, const float* rows, int64_t m);
  // Enqueues `m` rows of `bank` (queue k's pseudo-source features [Nq, F]) drawn at random
  // without replacement (the restore step, eq. 13).
  void restore(int64_t k, const Tensor& bank, int64_t m, Rng& rng);
  // centroids [K, F] = queue means.
  void centroids(float* out) const;
  // All queue features, [K * Nq, F] row-major, class k at rows [k Nq, (k+1) Nq).
  const Tensor& features() const { return data_; }
  const LongTensor& heads() const { return head_; }
  // Recomputes the running sums exactly from the stored rows.
  void resum();
  // Saved state: features, heads and the running sums (as raw bits, so a resumed run is
  // bit-identical to an uninterrupted one).
  LongTensor sums_bits() const;
  void load(const Tensor& features, const LongTensor& heads, const LongTensor& sums_bits);

 private:
  int64_t k_ = 0, nq_ = 0, f_ = 0;
  Tensor data_;     // [K * Nq, F]
  LongTensor head_; // [K]: next slot to overwrite (the oldest entry)
  std::vector<double> sum_;  // [K * F]
  std::vector<int32_t> perm_;  // scratch permutation for restore draws
};

}  // namespace comac::kernels
