#include "comac/methods/lame/affinity.h"

#include <algorithm>

#include <vector>

#include "tensor/error.h"
#include "tensor/threads.h"

namespace comac::methods {

namespace {
constexpr int64_t kChunk = 256;
}

int64_t linear_affinity_partials(int64_t n, int64_t d, int64_t K) { return ((n + kChunk - 1) / kChunk) * d * K; }

void linear_affinity_forward(float* out, double* partials, const float* f, const float* y, int64_t n, int64_t d,
                             int64_t K) {
  const int64_t chunks = (n + kChunk - 1) / kChunk, dk = d * K;
#pragma omp parallel for num_threads(comac::num_threads()) schedule(static)
  for (int64_t ch = 0; ch < chunks; ++ch) {
    double* t = partials + ch * dk;
    std::fill(t, t + dk, 0.0);
    for (int64_t i = ch * kChunk, end = std::min(n, (ch + 1) * kChunk); i < end; ++i)
      for (int64_t a = 0; a < d; ++a) {
        const double fa = f[i * d + a];
        for (int64_t c = 0; c < K; ++c) t[a * K + c] += fa * y[i * K + c];
      }
  }
  for (int64_t ch = 1; ch < chunks; ++ch)
    for (int64_t j = 0; j < dk; ++j) partials[j] += partials[ch * dk + j];
  const double* t = partials;
#pragma omp parallel for num_threads(comac::num_threads()) schedule(static)
  for (int64_t i = 0; i < n; ++i)
    for (int64_t c = 0; c < K; ++c) {
      double s = 0.0;
      for (int64_t a = 0; a < d; ++a) s += f[i * d + a] * t[a * K + c];
      out[i * K + c] = static_cast<float>(s);
    }
}

void linear_affinity_reference(float* out, const float* f, const float* y, int64_t n, int64_t d, int64_t K) {
  std::vector<double> w(static_cast<size_t>(n * n));
  for (int64_t i = 0; i < n; ++i)
    for (int64_t j = 0; j < n; ++j) {
      double s = 0.0;
      for (int64_t a = 0; a < d; ++a) s += static_cast<double>(f[i * d + a]) * f[j * d + a];
      w[static_cast<size_t>(i * n + j)] = s;
    }
  for (int64_t i = 0; i < n; ++i)
    for (int64_t c = 0; c < K; ++c) {
      double s = 0.0;
      for (int64_t j = 0; j < n; ++j) s += w[static_cast<size_t>(i * n + j)] * y[j * K + c];
      out[i * K + c] = static_cast<float>(s);
    }
}

void LinearAffinity::reset(const Tensor& features) {
  check_ndim(features, 2, "LAME linear affinity features");
  f_ = features;
}

void LinearAffinity::apply(float* out, const float* y, int64_t K) {
  const int64_t n = f_.size(0), d = f_.size(1);
  reserve_elements(partials_, linear_affinity_partials(n, d, K));
  linear_affinity_forward(out, partials_.data(), f_.data(), y, n, d, K);
}

KnnAffinity::KnnAffinity() { cholmod_start(&cc_); }
KnnAffinity::~KnnAffinity() { cholmod_finish(&cc_); }

void KnnAffinity::reset(const KnnGraph& g, bool symmetric) {
  n_ = g.n;
  symmetric_ = symmetric;
  const int64_t nnz = g.n * g.k;
  COMAC_CHECK(nnz < (int64_t{1} << 31), "LAME k-NN affinity: ", nnz, " entries overflow CHOLMOD's int indices");
  reserve_elements(colptr_, n_ + 1);
  reserve_elements(rows_, nnz);
  reserve_elements(vals_, nnz);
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
  reserve_elements(x_, n * K);
  reserve_elements(y_, n * K);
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
