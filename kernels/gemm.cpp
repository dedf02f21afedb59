#include "kernels/gemm.h"

#include "tensor/eigen_map.h"
#include "tensor/error.h"

namespace comac::kernels {

namespace {
void check_dims(const GemmDims& d) {
  COMAC_CHECK(d.M >= 0 && d.N >= 0 && d.K >= 0, "gemm: negative size M=", d.M, " N=", d.N, " K=", d.K);
}
int64_t ld_or(int64_t ld, int64_t packed) { return ld ? ld : packed; }
}  // namespace

void gemm(float* C, const float* A, const float* B, const GemmDims& d) {
  check_dims(d);
  if (d.M == 0 || d.N == 0) return;
  auto Cm = matrix_map(C, d.M, d.N, ld_or(d.ldc, d.N));
  if (d.K == 0 || d.alpha == 0.0f) {
    if (d.beta == 0.0f) Cm.setZero();
    else Cm *= d.beta;
    return;
  }
  const int64_t a_rows = d.trans_a ? d.K : d.M, a_cols = d.trans_a ? d.M : d.K;
  const int64_t b_rows = d.trans_b ? d.N : d.K, b_cols = d.trans_b ? d.K : d.N;
  auto Am = matrix_map(A, a_rows, a_cols, ld_or(d.lda, a_cols));
  auto Bm = matrix_map(B, b_rows, b_cols, ld_or(d.ldb, b_cols));
  // Eigen picks its kernel from the expression type, so each transpose case is spelled out.
  auto run = [&](const auto& a, const auto& b) {
    if (d.beta == 0.0f) {
      if (d.alpha == 1.0f) Cm.noalias() = a * b;
      else Cm.noalias() = d.alpha * (a * b);
    } else {
      if (d.beta != 1.0f) Cm *= d.beta;
      if (d.alpha == 1.0f) Cm.noalias() += a * b;
      else Cm.noalias() += d.alpha * (a * b);
    }
  };
  if (!d.trans_a && !d.trans_b) run(Am, Bm);
  else if (d.trans_a && !d.trans_b) run(Am.transpose(), Bm);
  else if (!d.trans_a && d.trans_b) run(Am, Bm.transpose());
  else run(Am.transpose(), Bm.transpose());
}

void gemm_reference(float* C, const float* A, const float* B, const GemmDims& d) {
  check_dims(d);
  const int64_t lda = ld_or(d.lda, d.trans_a ? d.M : d.K);
  const int64_t ldb = ld_or(d.ldb, d.trans_b ? d.K : d.N);
  const int64_t ldc = ld_or(d.ldc, d.N);
  for (int64_t i = 0; i < d.M; ++i) {
    for (int64_t j = 0; j < d.N; ++j) {
      double acc = 0.0;
      for (int64_t k = 0; k < d.K; ++k) {
        float a = d.trans_a ? A[k * lda + i] : A[i * lda + k];
        float b = d.trans_b ? B[j * ldb + k] : B[k * ldb + j];
        acc += static_cast<double>(a) * b;
      }
      float& c = C[i * ldc + j];
      c = static_cast<float>(d.alpha * acc + (d.beta == 0.0f ? 0.0 : static_cast<double>(d.beta) * c));
    }
  }
}

}  // namespace comac::kernels
