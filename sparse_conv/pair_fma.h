// The small-width inner kernel of the sparse conv's fast path: for a list of (in row, out row)
// pairs of one kernel offset, out[dst] += in[src] * W with W [ci, co], computed straight from
// the rows, with no gathered copy, no GEMM packing and no product buffer.
//
// Why: UNetSCN's embedded widths (8..80 channels) make each offset's GEMM tiny (K = ci = 8..80),
// and for those Eigen spends more time packing its operands than multiplying
// (bench_sparse_conv BM_SubmConvWidths). Each pair's product row is summed over ci in order,
// then added to its out row, so the result depends on the pairs and W only, never on blocking
// or threads. An out row must appear at most once in dst (true within one offset of a map).
#pragma once
#include <cstdint>

namespace comac::sparse {

// The output widths the kernel is built for (8, 16, ..., 64); others use the GEMM.
bool pair_fma_supports(int64_t co);

// out[dst[p] - out_row0] += in[src[p]] * w for p < m; in rows have ci floats, out rows co.
void pair_fma(float* out, int64_t out_row0, const float* in, const float* w, const int32_t* src,
              const int32_t* dst, int64_t m, int64_t ci, int64_t co);

// out[r] += in[r] * w for r < rows (the identity offset of a submanifold conv).
void identity_fma(float* out, const float* in, const float* w, int64_t rows, int64_t ci, int64_t co);

}  // namespace comac::sparse
