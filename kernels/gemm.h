// GEMM on row-major buffers: C[M,N] = alpha * op(A) * op(B) + beta * C.
// op(A) is [M,K] (A stored [K,M] when trans_a), op(B) is [K,N] (B stored [N,K] when trans_b).
// Leading dimensions default to the packed row length. beta == 0 overwrites C (NaN in C is
// not propagated). The fast path is Eigen's blocked GEMM, threaded when called outside a
// parallel region and serial inside one; gemm_reference is the plain triple loop beside it.
#pragma once
#include <cstdint>

namespace comac::kernels {

struct GemmDims {
  int64_t M = 0, N = 0, K = 0;
  bool trans_a = false, trans_b = false;
  float alpha = 1.0f, beta = 0.0f;
  int64_t lda = 0, ldb = 0, ldc = 0;  // 0: packed
};

void gemm(float* C, const float* A, const float* B, const GemmDims& d);
void gemm_reference(float* C, const float* A, const float* B, const GemmDims& d);

}  // namespace comac::kernels
