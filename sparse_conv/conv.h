// Sparse convolution over a rulebook: forward, input gradient, weight gradient.
//
// A RuleView lists, per kernel offset, pairs (in row, out row) with out[o] += in[i] * W[w]
// (W is [K, Cin, Cout]), plus an optional identity offset (out[i] += in[i] * W[w] for every
// row: the centre of a submanifold kernel). Every out list is ascending and holds a row at
// most once, which the maps of kernel_map.h guarantee.
//
// Fast path, output-tiled gather-GEMM-scatter: the output rows are cut into fixed tiles and
// the tiles run in parallel; a tile first takes the identity offset as one GEMM straight on
// the contiguous input rows, then for each offset finds its pairs by binary search in the
// ascending out list, gathers their input rows, multiplies them by W[w] (kernels::gemm, Eigen)
// and adds the product rows into the tile, which stays in cache; for output widths of 8 to 64
// by 8 (the embedded UNetSCN's) pair_fma does the same straight from the input rows,
// without the gathered copy, Eigen's packing and the product buffer. Each output row sums its
// offsets in one fixed order and no two threads write one row, so there are no atomics and
// the result is the same bit for bit at any thread count (tiles depend on the shape only).
// The input gradient is the same kernel over the swapped view with W transposed; the weight
// gradient runs one task per offset (each owns its dW[w]) over fixed chunks of pairs.
#pragma once
#include <cstdint>

#include "sparse_conv/kernel_map.h"

namespace comac::sparse {

struct RuleEntry {
  const int32_t* in = nullptr;
  const int32_t* out = nullptr;
  int64_t count = 0;
  int32_t weight = 0;
};

struct RuleView {
  int64_t n_in = 0, n_out = 0;
  int32_t identity_weight = -1;  // >= 0: the identity offset uses W[identity_weight] (n_in == n_out)
  int num_entries = 0;
  RuleEntry entries[kSubmVolume];
  int64_t pairs() const;  // all (in, out) pairs, the identity's included
  // in <-> out: the transposed convolution, and the input gradient's map.
  RuleView swapped() const;
};

RuleView subm_view(const SubmMap& m);  // out = in sites; W [27, Cin, Cout]
RuleView down_view(const DownMap& m);  // children -> parents; W [8, Cin, Cout]
RuleView up_view(const DownMap& m);    // parents -> children (down_view swapped); W [8, Cin, Cout]

struct ConvDims {
  int64_t cin = 0, cout = 0, volume = 0;  // W is [volume, cin, cout]
};

// Tuning of the fast path: 0 picks the output tile from the shape (conv_tile_rows). A tile of
// n_out rows is the plain per-offset gather-GEMM-scatter (one GEMM per offset).
// direct: output widths pair_fma supports (8, 16, ..., 64) skip the gather-GEMM-scatter and run
// pair_fma straight from the rows; false keeps the GEMM (the benchmarks compare the two).
struct ConvTuning {
  int64_t tile_rows = 0;
  bool direct = true;
};
int64_t conv_tile_rows(int64_t n_out);

// out [n_out, cout] = sum over offsets (overwritten); in [n_in, cin]; w [volume, cin, cout].
void sparse_conv_forward(float* out, const float* in, const float* w, const RuleView& v, const ConvDims& d,
                         const ConvTuning& t = {});
// din [n_in, cin] += dout [n_out, cout] * W^T along the swapped pairs.
void sparse_conv_backward_input(float* din, const float* dout, const float* w, const RuleView& v, const ConvDims& d,
                                const ConvTuning& t = {});
// dw [volume, cin, cout] += in^T * dout per offset.
void sparse_conv_backward_weight(float* dw, const float* in, const float* dout, const RuleView& v,
                                 const ConvDims& d);

// Plain references: one pair at a time, double accumulation.
void sparse_conv_forward_reference(float* out, const float* in, const float* w, const RuleView& v,
                                   const ConvDims& d);
void sparse_conv_backward_input_reference(float* din, const float* dout, const float* w, const RuleView& v,
                                          const ConvDims& d);
void sparse_conv_backward_weight_reference(float* dw, const float* in, const float* dout, const RuleView& v,
                                           const ConvDims& d);

}  // namespace comac::sparse
