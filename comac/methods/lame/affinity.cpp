#include "comac/methods/lame/affinity.h"

#include <algorithm>

#include "kernels/gemm.h"
#include "tensor/error.h"

namespace comac::methods {

void LinearAffinity::reset(const Tensor& features) {
  check_ndim(features, 2, "LAME linear affinity features");
  f_ = features;
}

void LinearAffinity::apply(float* out, const float* y, int64_t K) {
  const int64_t n = f_.size(0), d = f_.size(1);
  if (!t_.defined() || t_.numel() != d * K) t_ = Tensor::empty({d, K});
  // t [d, K] = F^T y; out [N, K] = F t.
  kernels::gemm(t_.data(), f_.data(), y, {.M = d, .N = K, .K = n, .trans_a = true});
  kernels::gemm(out, f_.data(), t_.data(), {.M = n, .N = K, .K = d});
}

KnnAffinity::KnnAffinity() { cholmod_start(&cc_); }
KnnAffinity::~KnnAffinity() { cholmod_finish(&cc_); }

void KnnAffinity::reset(const KnnGraph& g, bool symmetric) {
  n_ = g.n;
  symmetric_ = symmetric;
  const int64_t nnz = g.n * g.k;
  COMAC_CHECK(nnz < (int64_t{1} << 31), "LAME k-NN affinity: ", nnz, " entries overflow CHOLMOD's int indices");
  if (colptr_.numel() < n_ + 1) colptr_ = IntTensor::empty({n_ + 1});
  if (rows_.numel() < std::max<int64_t>(nnz, 1)) {
    rows_ = IntTensor::empty({std::max<int64_t>(nnz, 1)});
    vals_ = BasicTensor<double>::empty({std::max<int64_t>(nnz, 1)});
  }
  int32_t* p = colptr_.data();
  int32_t* r = rows_.data();
  double* x = vals_.data();
  for (int64_t i = 0; i < n_; ++i) {
    p[i] = static_cast<int32_t>(i * g.k);
    std::copy(g.neighbours.data() + i * g.k, g.neighbours.data() + (i + 1) * g.k, r + i * g.k);
    std::sort(r + i * g.k, r + (i + 1) * g.k);  // CHOLMOD's sorted columns
  }
  p[n_] = static_cast<int32_t>(nnz);
  std::fill(x, x + nnz, 1.0);
  A_ = cholmod_sparse{};
  A_.nrow = A_.ncol = static_cast<size_t>(n_);
  A_.nzmax = static_cast<size_t>(std::max<int64_t>(nnz, 1));
  A_.p = p;
  A_.i = r;
  A_.x = x;
  A_.stype = 0;
  A_.itype = CHOLMOD_INT;
  A_.xtype = CHOLMOD_REAL;
  A_.dtype = CHOLMOD_DOUBLE;
  A_.sorted = 1;
  A_.packed = 1;
}

void KnnAffinity::apply(float* out, const float* y, int64_t K) {
  const int64_t n = n_;
  if (x_.numel() < n * K) {
    x_ = BasicTensor<double>::empty({n * K});
    y_ = BasicTensor<double>::empty({n * K});
  }
  double* xd = x_.data();
  double* yd = y_.data();
  for (int64_t i = 0; i < n; ++i)
    for (int64_t c = 0; c < K; ++c) xd[i + c * n] = y[i * K + c];
  auto dense = [&](double* data) {
    cholmod_dense d{};
    d.nrow = static_cast<size_t>(n);
    d.ncol = static_cast<size_t>(K);
    d.nzmax = static_cast<size_t>(n * K);
    d.d = static_cast<size_t>(n);
    d.x = data;
    d.xtype = CHOLMOD_REAL;
    d.dtype = CHOLMOD_DOUBLE;
    return d;
  };
  cholmod_dense X = dense(xd), Y = dense(yd);
  // A = W^T: W y = A^T y (transpose = 1); W^T y = A y.
  double one[2] = {symmetric_ ? 0.5 : 1.0, 0}, zero[2] = {0, 0}, keep[2] = {1, 0};
  COMAC_CHECK(cholmod_sdmult(&A_, 1, one, zero, &X, &Y, &cc_), "LAME k-NN affinity: cholmod_sdmult failed (status ",
              cc_.status, ")");
  if (symmetric_)
    COMAC_CHECK(cholmod_sdmult(&A_, 0, one, keep, &X, &Y, &cc_),
                "LAME k-NN affinity: cholmod_sdmult failed (status ", cc_.status, ")");
  for (int64_t i = 0; i < n; ++i)
    for (int64_t c = 0; c < K; ++c) out[i * K + c] = static_cast<float>(yd[i + c * n]);
}

}  // namespace comac::methods
