#include "kernels/gemm.h"

#include <omp.h>

#include <algorithm>

#include "tensor/arena.h"
#include "tensor/eigen_map.h"
#include "tensor/error.h"
#include "tensor/threads.h"
#include "tensor/work_counter.h"

namespace comac::kernels {

namespace {

using Index = Eigen::Index;
using Traits = Eigen::internal::gebp_traits<float, float>;

void check_dims(const GemmDims& d) {
  COMAC_CHECK(d.M >= 0 && d.N >= 0 && d.K >= 0, "gemm: negative size M=", d.M, " N=", d.N, " K=", d.K);
}
int64_t ld_or(int64_t ld, int64_t packed) { return ld ? ld : packed; }
Index round_up(Index a, Index b) { return (a + b - 1) / b * b; }

// Eigen's serial GEMM packs into blocking.blockA() / blockB() when they are set, and only
// mallocs (or allocas) when they are null: pointing them at arena memory makes a call
// allocation-free once the arena is warm.
class OwnedBlocking : public Eigen::internal::level3_blocking<float, float> {
 public:
  OwnedBlocking(Index mc, Index nc, Index kc, float* a, float* b) {
    m_mc = mc, m_nc = nc, m_kc = kc;
    m_blockA = a, m_blockB = b;
  }
};

// Problems below this many FLOPs run on the calling thread (a parallel region costs ~5 us).
constexpr double kMinParallelFlops = 4.0e6;
constexpr Index kMaxParts = 8;     // parts of the split dimension
constexpr Index kMinPartLen = 64;  // rows or columns per part, at least

// In Eigen's column-major terms C^T[N, M] = op(B)^T[N, K] * op(A)^T[K, M]: the GEMM's "rows"
// are our N, its "columns" our M. The plan depends on the sizes only, never on the thread
// count: the cache blocking (kc, mc, nc) is Eigen's serial heuristic, and the larger of rows
// and columns is cut at multiples of its block size into `parts` runs. Every element then
// sees the same blocks, the same micro-kernel path and the same order of its K sum whether
// the parts run on one thread or many, so the bits do not depend on the thread count.
struct Plan {
  Index rows, cols, depth;
  Index kc, mc, nc;
  bool split_rows;
  Index blocks, parts;  // blocks of the split dimension, cut into `parts` contiguous runs
};

Plan make_plan(Index rows, Index cols, Index depth) {
  Plan p{rows, cols, depth, depth, rows, cols, rows >= cols, 1, 1};
  Eigen::internal::computeProductBlockingSizes<float, float, 1, Index>(p.kc, p.mc, p.nc, 1);
  const Index len = p.split_rows ? rows : cols;
  Index parts = 1;
  if (2.0 * rows * cols * depth >= kMinParallelFlops)
    while (parts < kMaxParts && len / (2 * parts) >= kMinPartLen) parts *= 2;
  if (p.split_rows) {
    p.mc = std::min(p.mc, round_up((rows + parts - 1) / parts, Traits::mr));
    p.blocks = (rows + p.mc - 1) / p.mc;
  } else {
    p.nc = std::min(p.nc, round_up((cols + parts - 1) / parts, Traits::nr));
    p.blocks = (cols + p.nc - 1) / p.nc;
  }
  p.parts = std::min(parts, p.blocks);
  return p;
}

// One serial GEMM over the part's slice. Packing buffers: block_a [kc * mc] and block_b
// [kc * nc] of the plan when given (every part fits them), else from the calling thread's arena
// at the part's size.
template <int LhsOrder, int RhsOrder>
void run_part(const Plan& p, Index part, const float* lhs, Index lhs_ld, const float* rhs, Index rhs_ld, float* res,
              Index res_ld, float alpha, float beta, float* block_a = nullptr, float* block_b = nullptr) {
  const Index b0 = part * p.blocks / p.parts, b1 = (part + 1) * p.blocks / p.parts;
  Index r0 = 0, r1 = p.rows, c0 = 0, c1 = p.cols;
  if (p.split_rows) r0 = b0 * p.mc, r1 = std::min(p.rows, b1 * p.mc);
  else c0 = b0 * p.nc, c1 = std::min(p.cols, b1 * p.nc);
  float* out = res + r0 + c0 * res_ld;
  // beta: C^T columns are rows of C (contiguous, r1 - r0 long).
  for (Index c = 0; c < c1 - c0; ++c) {
    float* col = out + c * res_ld;
    if (beta == 0.0f) std::fill(col, col + (r1 - r0), 0.0f);
    else if (beta != 1.0f)
      for (Index r = 0; r < r1 - r0; ++r) col[r] *= beta;
  }
  const float* l = lhs + (LhsOrder == Eigen::ColMajor ? r0 : r0 * lhs_ld);
  const float* rr = rhs + (RhsOrder == Eigen::ColMajor ? c0 * rhs_ld : c0);
  Arena& arena = thread_arena();
  Arena::Scope scope(arena);
  if (!block_a) {
    const Index mc = std::min(p.mc, r1 - r0), nc = std::min(p.nc, c1 - c0);
    block_a = arena.alloc<float>(static_cast<size_t>(p.kc * mc));
    block_b = arena.alloc<float>(static_cast<size_t>(p.kc * nc));
  }
  OwnedBlocking blocking(p.mc, p.nc, p.kc, block_a, block_b);
  Eigen::internal::general_matrix_matrix_product<Index, float, LhsOrder, false, float, RhsOrder, false,
                                                 Eigen::ColMajor, 1>::run(r1 - r0, c1 - c0, p.depth, l, lhs_ld, rr,
                                                                          rhs_ld, out, 1, res_ld, alpha, blocking,
                                                                          nullptr);
}

template <int LhsOrder, int RhsOrder>
void run_plan(const Plan& p, const float* lhs, Index lhs_ld, const float* rhs, Index rhs_ld, float* res, Index res_ld,
              float alpha, float beta) {
  const bool threaded = p.parts > 1 && num_threads() > 1 && !omp_in_parallel() && omp_get_level() == 0;
  if (!threaded) {
    for (Index part = 0; part < p.parts; ++part)
      run_part<LhsOrder, RhsOrder>(p, part, lhs, lhs_ld, rhs, rhs_ld, res, res_ld, alpha, beta);
    return;
  }
  // Every thread of the team takes its packing buffers for the largest part before it takes
  // any part: which parts a thread gets varies from call to call (dynamic, and a loaded host
  // may hand all of them to one thread), but what its arena must hold does not, so a warm
  // loop never grows an arena because a thread got its first part late.
#pragma omp parallel num_threads(comac::num_threads())
  {
    Arena& arena = thread_arena();
    Arena::Scope scope(arena);
    float* block_a = arena.alloc<float>(static_cast<size_t>(p.kc * p.mc));
    float* block_b = arena.alloc<float>(static_cast<size_t>(p.kc * p.nc));
#pragma omp for schedule(dynamic, 1)
    for (Index part = 0; part < p.parts; ++part)
      run_part<LhsOrder, RhsOrder>(p, part, lhs, lhs_ld, rhs, rhs_ld, res, res_ld, alpha, beta, block_a, block_b);
  }
}

}  // namespace

void gemm(float* C, const float* A, const float* B, const GemmDims& d) {
  check_dims(d);
  // 2 M N K FLOPs; A and B read, C written (and read first unless beta == 0).
  work::Count counted(
      work::contraction(d.M * d.N * d.K, work::kFloat * (d.M * d.K + d.K * d.N + (d.beta == 0.0f ? 1 : 2) * d.M * d.N)));
  if (d.M == 0 || d.N == 0) return;
  const int64_t ldc = ld_or(d.ldc, d.N);
  if (d.K == 0 || d.alpha == 0.0f) {
    for (int64_t i = 0; i < d.M; ++i) {
      float* row = C + i * ldc;
      if (d.beta == 0.0f) std::fill(row, row + d.N, 0.0f);
      else
        for (int64_t j = 0; j < d.N; ++j) row[j] *= d.beta;
    }
    return;
  }
  const int64_t lda = ld_or(d.lda, d.trans_a ? d.M : d.K), ldb = ld_or(d.ldb, d.trans_b ? d.K : d.N);
  // lhs = op(B)^T [N, K]: B [K, N] row-major is that matrix column-major; B^T stored [N, K]
  // row-major is it row-major. rhs = op(A)^T [K, M] likewise.
  const Plan p = make_plan(d.N, d.M, d.K);
  constexpr int Col = Eigen::ColMajor, Row = Eigen::RowMajor;
  if (!d.trans_b && !d.trans_a) run_plan<Col, Col>(p, B, ldb, A, lda, C, ldc, d.alpha, d.beta);
  else if (!d.trans_b && d.trans_a) run_plan<Col, Row>(p, B, ldb, A, lda, C, ldc, d.alpha, d.beta);
  else if (d.trans_b && !d.trans_a) run_plan<Row, Col>(p, B, ldb, A, lda, C, ldc, d.alpha, d.beta);
  else run_plan<Row, Row>(p, B, ldb, A, lda, C, ldc, d.alpha, d.beta);
}

void gemm_eigen_product(float* C, const float* A, const float* B, const GemmDims& d) {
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
