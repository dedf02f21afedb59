// LAME's affinity W applied to the assignment matrix Y [N, K] (mariodoebler/test-time-
// adaptation:classification/methods/lame.py), never as a dense N x N matrix:
//   linear  W = F F^T over the L2-normalised features F [N, d] (what the paper used),
//           applied as F (F^T Y): two thin GEMMs, O(N d K);
//   k-NN    W_ij = 1 when j is among the k nearest points of i (self excluded; over the 3D
//           points, see knn_graph.h), a CHOLMOD sparse matrix of N k ones; W Y by
//           cholmod_sdmult. The optional symmetric form (W + W^T) / 2 is two products with
//           the same matrix (A^T Y and A Y), so W^T is never formed either.
#pragma once
#include <cholmod.h>

#include <algorithm>

#include "comac/methods/lame/knn_graph.h"
#include "tensor/tensor.h"

namespace comac::methods {

// Reusable scratch: t holds at least n elements (reallocated only when it must grow).
template <class T>
void reserve_elements(BasicTensor<T>& t, int64_t n) {
  if (!t.defined() || t.numel() < n) t = BasicTensor<T>::empty({std::max<int64_t>(n, 1)});
}

class Affinity {
 public:
  virtual ~Affinity() = default;
  // out [N, K] = W y, y [N, K] (row-major floats).
  virtual void apply(float* out, const float* y, int64_t K) = 0;
  virtual int64_t size() const = 0;
};

// out [n, K] = F (F^T y), F [n, d]: t [d, K] = F^T y summed over fixed chunks of 256 rows
// (double partials [chunks, d, K] added in chunk order, so the same at any thread count), then
// out = F t row by row. (Eigen's threaded GEMM spends milliseconds on the thin F^T y.)
void linear_affinity_forward(float* out, double* partials, const float* f, const float* y, int64_t n, int64_t d,
                             int64_t K);
int64_t linear_affinity_partials(int64_t n, int64_t d, int64_t K);  // doubles `partials` needs
// The reference: W = F F^T formed densely (double), out = W y.
void linear_affinity_reference(float* out, const float* f, const float* y, int64_t n, int64_t d, int64_t K);

class LinearAffinity : public Affinity {
 public:
  // features [N, d], L2-normalised by the caller (shared: it must not change before apply).
  void reset(const Tensor& features);
  void apply(float* out, const float* y, int64_t K) override;
  int64_t size() const override { return f_.defined() ? f_.size(0) : 0; }

 private:
  Tensor f_;
  BasicTensor<double> partials_;
};

class KnnAffinity : public Affinity {
 public:
  KnnAffinity();
  ~KnnAffinity() override;
  KnnAffinity(const KnnAffinity&) = delete;
  KnnAffinity& operator=(const KnnAffinity&) = delete;
  // The matrix of a graph: A = W^T in CHOLMOD's compressed columns (column i lists the
  // neighbours of i, ascending), held in reusable buffers.
  void reset(const KnnGraph& g, bool symmetric);
  void apply(float* out, const float* y, int64_t K) override;
  int64_t size() const override { return n_; }
  const cholmod_sparse& matrix() const { return A_; }

 private:
  cholmod_common cc_;
  cholmod_sparse A_{};
  IntTensor colptr_, rows_;
  BasicTensor<double> vals_, x_, y_;  // x_, y_: column-major [N, K] scratch
  int64_t n_ = 0;
  bool symmetric_ = false;
};

}  // namespace comac::methods
