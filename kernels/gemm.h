// GEMM on row-major buffers: C[M,N] = alpha * op(A) * op(B) + beta * C.
// op(A) is [M,K] (A stored [K,M] when trans_a), op(B) is [K,N] (B stored [N,K] when trans_b).
// Leading dimensions default to the packed row length. beta == 0 overwrites C (NaN in C is
// not propagated).
//
// gemm: Eigen's serial blocked GEMM kernel (general_matrix_matrix_product) with its packing
// buffers in the calling thread's arena, so a warm call allocates nothing. Called outside a
// parallel region with num_threads() > 1, the larger of M and N is cut into up to 8 parts
// (a split that depends on the sizes only), each part a serial GEMM, run over OpenMP; inside
// a parallel region it runs serially. The bits are the same at any thread count.
// gemm_eigen_product: the former path through Eigen's product expression (mallocs its
// packing buffers per call and threads with Eigen's own spin-waiting scheme); kept for
// benchmarks. gemm_reference: the plain triple loop, double accumulation.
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
void gemm_eigen_product(float* C, const float* A, const float* B, const GemmDims& d);
void gemm_reference(float* C, const float* A, const float* B, const GemmDims& d);

}  // namespace comac::kernels
