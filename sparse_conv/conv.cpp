#include "sparse_conv/conv.h"

#include <algorithm>
#include <vector>

#include "kernels/gemm.h"
#include "sparse_conv/pair_fma.h"
#include "tensor/arena.h"
#include "tensor/threads.h"
#include "tensor/work_counter.h"

namespace comac::sparse {

namespace k = comac::kernels;

int64_t RuleView::pairs() const {
  int64_t p = identity_weight >= 0 ? n_out : 0;
  for (int e = 0; e < num_entries; ++e) p += entries[e].count;
  return p;
}

RuleView RuleView::swapped() const {
  RuleView s = *this;
  std::swap(s.n_in, s.n_out);
  for (int e = 0; e < num_entries; ++e) std::swap(s.entries[e].in, s.entries[e].out);
  return s;
}

RuleView subm_view(const SubmMap& m) {
  RuleView v;
  v.n_in = v.n_out = m.num_sites;
  v.identity_weight = kSubmCentre;
  // Offset h: out[a] += in[b] W[h] (b = a + d_h); its mirror: out[b] += in[a] W[26 - h].
  for (int h = 0; h < kSubmHalf; ++h) {
    if (m.count(h) == 0) continue;
    v.entries[v.num_entries++] = {m.neighbour(h), m.site(h), m.count(h), h};
    v.entries[v.num_entries++] = {m.site(h), m.neighbour(h), m.count(h), kSubmVolume - 1 - h};
  }
  return v;
}

RuleView down_view(const DownMap& m) {
  RuleView v;
  v.n_in = m.num_in;
  v.n_out = m.num_out;
  for (int o = 0; o < kDownVolume; ++o)
    if (m.count(o) > 0) v.entries[v.num_entries++] = {m.child(o), m.parent(o), m.count(o), o};
  return v;
}

RuleView up_view(const DownMap& m) { return down_view(m).swapped(); }

namespace {

void check_view(const RuleView& v, const ConvDims& d, const char* what) {
  COMAC_CHECK(d.cin >= 0 && d.cout >= 0 && d.volume > 0, what, ": bad sizes cin ", d.cin, ", cout ", d.cout,
              ", volume ", d.volume);
  COMAC_CHECK(v.identity_weight < d.volume, what, ": identity offset ", v.identity_weight, " of a ", d.volume,
              "-offset kernel");
  COMAC_CHECK(v.identity_weight < 0 || v.n_in == v.n_out, what, ": identity offset between ", v.n_in, " and ",
              v.n_out, " rows");
  bool used[kSubmVolume] = {};
  if (v.identity_weight >= 0) used[v.identity_weight] = true;
  for (int e = 0; e < v.num_entries; ++e) {
    const int32_t w = v.entries[e].weight;
    COMAC_CHECK(w >= 0 && w < d.volume, what, ": offset ", w, " of a ", d.volume, "-offset kernel");
    COMAC_CHECK(!used[w], what, ": offset ", w, " listed twice");
    used[w] = true;
  }
}

// W[w] as pair_fma takes it, [ci, co], for every offset the view uses: w itself, or (trans_w)
// each [co, ci] block transposed once into `arena` (the caller's scope spans the tiles).
const float* direct_weights(Arena& arena, const float* w, const RuleView& v, int64_t ci, int64_t co, bool trans_w) {
  if (!trans_w) return w;
  const int64_t wsize = ci * co;
  int32_t last = v.identity_weight;
  for (int e = 0; e < v.num_entries; ++e) last = std::max(last, v.entries[e].weight);
  float* t = arena.alloc<float>(static_cast<size_t>((last + 1) * wsize));
  const auto transpose = [&](int32_t k) {
    const float* src = w + k * wsize;  // [co, ci]
    float* dst = t + k * wsize;        // [ci, co]
    for (int64_t j = 0; j < co; ++j)
      for (int64_t c = 0; c < ci; ++c) dst[c * co + j] = src[j * ci + c];
  };
  if (v.identity_weight >= 0) transpose(v.identity_weight);
  for (int e = 0; e < v.num_entries; ++e) transpose(v.entries[e].weight);
  return t;
}

// The tiled gather-GEMM-scatter (see conv.h). ci/co are the kernel's own in/out widths; with
// trans_w the weights W[w] are stored [co, ci] and used transposed (the input gradient). Widths
// pair_fma supports skip the gather and the GEMM (direct, unless the tuning asks for the GEMM).
void conv_tiled(float* out, const float* in, const float* w, const RuleView& v, int64_t ci, int64_t co, bool trans_w,
                bool accumulate, int64_t tile, bool allow_direct) {
  const int64_t n_out = v.n_out;
  if (n_out == 0 || co == 0) return;
  const int64_t tiles = (n_out + tile - 1) / tile;
  const int64_t wsize = ci * co;
  const bool direct = allow_direct && ci > 0 && pair_fma_supports(co);
  Arena& caller_arena = thread_arena();
  Arena::Scope caller_scope(caller_arena);
  const float* wd = direct ? direct_weights(caller_arena, w, v, ci, co, trans_w) : nullptr;
  // Always a parallel region, even for one tile: inside a team of one, Eigen would fork its
  // own threads for the GEMMs (and change their blocking, hence their rounding).
#pragma omp parallel for num_threads(comac::num_threads()) schedule(dynamic, 1)
  for (int64_t t = 0; t < tiles; ++t) {
    const int64_t r0 = t * tile, r1 = std::min(n_out, r0 + tile), rows = r1 - r0;
    float* o = out + r0 * co;
    if (!accumulate) std::fill(o, o + rows * co, 0.0f);
    if (direct) {
      if (v.identity_weight >= 0) identity_fma(o, in + r0 * ci, wd + v.identity_weight * wsize, rows, ci, co);
      for (int e = 0; e < v.num_entries; ++e) {
        const RuleEntry& en = v.entries[e];
        const int32_t* lo = std::lower_bound(en.out, en.out + en.count, static_cast<int32_t>(r0));
        const int32_t* hi = std::lower_bound(lo, en.out + en.count, static_cast<int32_t>(r1));
        if (hi > lo) pair_fma(o, r0, in, wd + en.weight * wsize, en.in + (lo - en.out), lo, hi - lo, ci, co);
      }
      continue;
    }
    if (v.identity_weight >= 0 && ci > 0)
      k::gemm(o, in + r0 * ci, w + v.identity_weight * wsize,
              {.M = rows, .N = co, .K = ci, .trans_b = trans_w, .beta = 1.0f});
    if (ci == 0) continue;
    Arena& arena = thread_arena();
    Arena::Scope scope(arena);
    float* g = arena.alloc<float>(static_cast<size_t>(rows * ci));
    float* y = arena.alloc<float>(static_cast<size_t>(rows * co));
    for (int e = 0; e < v.num_entries; ++e) {
      const RuleEntry& en = v.entries[e];
      const int32_t* lo = std::lower_bound(en.out, en.out + en.count, static_cast<int32_t>(r0));
      const int32_t* hi = std::lower_bound(lo, en.out + en.count, static_cast<int32_t>(r1));
      const int64_t m = hi - lo;
      if (m == 0) continue;
      const int32_t* src = en.in + (lo - en.out);
      for (int64_t p = 0; p < m; ++p) {
        const float* s = in + static_cast<int64_t>(src[p]) * ci;
        float* dst = g + p * ci;
        for (int64_t c = 0; c < ci; ++c) dst[c] = s[c];
      }
      // beta = 1 on a zeroed buffer: Eigen's beta = 0 path zeroes a strided map row by row.
      std::fill(y, y + m * co, 0.0f);
      k::gemm(y, g, w + en.weight * wsize, {.M = m, .N = co, .K = ci, .trans_b = trans_w, .beta = 1.0f});
      for (int64_t p = 0; p < m; ++p) {
        float* dst = o + (static_cast<int64_t>(lo[p]) - r0) * co;
        const float* s = y + p * co;
        for (int64_t c = 0; c < co; ++c) dst[c] += s[c];
      }
    }
  }
}

constexpr int64_t kWeightChunk = 2048;  // pairs per GEMM of the weight gradient

// One pass's work (the forward, or either gradient): 2 FLOPs per multiply-add, pairs x cin x
// cout of them; bytes: `floats` of rows and weights read and written (an accumulated output
// counts twice) and the listed pairs' two int32 indices (the identity offset lists none).
work::Work pass_work(const RuleView& v, const ConvDims& d, int64_t floats) {
  const int64_t pairs = v.pairs(), listed = pairs - (v.identity_weight >= 0 ? v.n_out : 0);
  return work::contraction(pairs * d.cin * d.cout, work::kFloat * (floats + 2 * listed));
}

}  // namespace

int64_t conv_tile_rows(int64_t n_out) {
  // From BM_LevelSubmConv (the UNetSCN levels of the bench-scan frame, 16..224 channels,
  // 440..20,079 sites): one thread is 3-10% faster at 512-2048 rows a tile than at 64-256 (the
  // per-offset GEMMs get longer), and the time is flat from 512 to 2048; beyond that the tile
  // falls out of L2. At least 8 tiles keep two threads balanced under dynamic scheduling. The
  // tile depends on the shape only, never on the thread count.
  return std::clamp<int64_t>((n_out + 7) / 8, 64, 2048);
}

void sparse_conv_forward(float* out, const float* in, const float* w, const RuleView& v, const ConvDims& d,
                         const ConvTuning& t) {
  check_view(v, d, "sparse_conv_forward");
  work::Count counted(pass_work(v, d, v.n_in * d.cin + d.volume * d.cin * d.cout + v.n_out * d.cout));
  const int64_t tile = t.tile_rows > 0 ? t.tile_rows : conv_tile_rows(v.n_out);
  conv_tiled(out, in, w, v, d.cin, d.cout, false, false, tile, t.direct);
}

void sparse_conv_backward_input(float* din, const float* dout, const float* w, const RuleView& v, const ConvDims& d,
                                const ConvTuning& t) {
  check_view(v, d, "sparse_conv_backward_input");
  work::Count counted(pass_work(v, d, v.n_out * d.cout + d.volume * d.cin * d.cout + 2 * v.n_in * d.cin));
  const RuleView s = v.swapped();
  const int64_t tile = t.tile_rows > 0 ? t.tile_rows : conv_tile_rows(s.n_out);
  conv_tiled(din, dout, w, s, d.cout, d.cin, true, true, tile, t.direct);
}

void sparse_conv_backward_weight(float* dw, const float* in, const float* dout, const RuleView& v,
                                 const ConvDims& d) {
  check_view(v, d, "sparse_conv_backward_weight");
  work::Count counted(pass_work(v, d, v.n_in * d.cin + v.n_out * d.cout + 2 * d.volume * d.cin * d.cout));
  const int64_t cin = d.cin, cout = d.cout, wsize = cin * cout;
  if (wsize == 0) return;
  const int has_id = v.identity_weight >= 0 ? 1 : 0;
  const int tasks = has_id + v.num_entries;
  // Always a parallel region: see conv_tiled.
#pragma omp parallel for num_threads(comac::num_threads()) schedule(dynamic, 1)
  for (int task = 0; task < tasks; ++task) {
    if (task < has_id) {
      float* g = dw + v.identity_weight * wsize;
      for (int64_t r0 = 0; r0 < v.n_out; r0 += kWeightChunk) {
        const int64_t rows = std::min(kWeightChunk, v.n_out - r0);
        k::gemm(g, in + r0 * cin, dout + r0 * cout,
                {.M = cin, .N = cout, .K = rows, .trans_a = true, .beta = 1.0f});
      }
      continue;
    }
    const RuleEntry& en = v.entries[task - has_id];
    float* g = dw + en.weight * wsize;
    Arena& arena = thread_arena();
    Arena::Scope scope(arena);
    const int64_t cap = std::min(kWeightChunk, en.count);
    float* gi = arena.alloc<float>(static_cast<size_t>(std::max<int64_t>(cap, 1) * cin));
    float* go = arena.alloc<float>(static_cast<size_t>(std::max<int64_t>(cap, 1) * cout));
    for (int64_t p0 = 0; p0 < en.count; p0 += kWeightChunk) {
      const int64_t m = std::min(kWeightChunk, en.count - p0);
      for (int64_t p = 0; p < m; ++p) {
        const float* si = in + static_cast<int64_t>(en.in[p0 + p]) * cin;
        const float* so = dout + static_cast<int64_t>(en.out[p0 + p]) * cout;
        for (int64_t c = 0; c < cin; ++c) gi[p * cin + c] = si[c];
        for (int64_t c = 0; c < cout; ++c) go[p * cout + c] = so[c];
      }
      k::gemm(g, gi, go, {.M = cin, .N = cout, .K = m, .trans_a = true, .beta = 1.0f});
    }
  }
}

// ---- references ------------------------------------------------------------------------

namespace {
// Calls f(in_row, out_row, weight) for every pair of the view, the identity's first.
template <class F>
void for_each_pair(const RuleView& v, F f) {
  if (v.identity_weight >= 0)
    for (int64_t i = 0; i < v.n_out; ++i) f(i, i, v.identity_weight);
  for (int e = 0; e < v.num_entries; ++e)
    for (int64_t p = 0; p < v.entries[e].count; ++p) f(v.entries[e].in[p], v.entries[e].out[p], v.entries[e].weight);
}
}  // namespace

void sparse_conv_forward_reference(float* out, const float* in, const float* w, const RuleView& v,
                                   const ConvDims& d) {
  check_view(v, d, "sparse_conv_forward_reference");
  const int64_t ci = d.cin, co = d.cout;
  std::vector<double> acc(static_cast<size_t>(v.n_out * co), 0.0);
  for_each_pair(v, [&](int64_t i, int64_t o, int32_t k) {
    const float* W = w + k * ci * co;
    for (int64_t c = 0; c < ci; ++c)
      for (int64_t j = 0; j < co; ++j) acc[o * co + j] += static_cast<double>(in[i * ci + c]) * W[c * co + j];
  });
  for (int64_t i = 0; i < v.n_out * co; ++i) out[i] = static_cast<float>(acc[i]);
}

void sparse_conv_backward_input_reference(float* din, const float* dout, const float* w, const RuleView& v,
                                          const ConvDims& d) {
  check_view(v, d, "sparse_conv_backward_input_reference");
  const int64_t ci = d.cin, co = d.cout;
  std::vector<double> acc(static_cast<size_t>(v.n_in * ci), 0.0);
  for_each_pair(v, [&](int64_t i, int64_t o, int32_t k) {
    const float* W = w + k * ci * co;
    for (int64_t c = 0; c < ci; ++c)
      for (int64_t j = 0; j < co; ++j) acc[i * ci + c] += static_cast<double>(dout[o * co + j]) * W[c * co + j];
  });
  for (int64_t i = 0; i < v.n_in * ci; ++i) din[i] += static_cast<float>(acc[i]);
}

void sparse_conv_backward_weight_reference(float* dw, const float* in, const float* dout, const RuleView& v,
                                           const ConvDims& d) {
  check_view(v, d, "sparse_conv_backward_weight_reference");
  const int64_t ci = d.cin, co = d.cout;
  std::vector<double> acc(static_cast<size_t>(d.volume * ci * co), 0.0);
  for_each_pair(v, [&](int64_t i, int64_t o, int32_t k) {
    for (int64_t c = 0; c < ci; ++c)
      for (int64_t j = 0; j < co; ++j)
        acc[(k * ci + c) * co + j] += static_cast<double>(in[i * ci + c]) * dout[o * co + j];
  });
  for (int64_t i = 0; i < d.volume * ci * co; ++i) dw[i] += static_cast<float>(acc[i]);
}

}  // namespace comac::sparse
