#include "kernels/conv2d_at.h"

#include <algorithm>
#include <cstring>

#include "kernels/gemm.h"
#include "tensor/arena.h"
#include "tensor/error.h"
#include "tensor/threads.h"

namespace comac::kernels {

namespace {
constexpr int64_t kBlock = 64;    // points per im2col block (its rows stay in L2)
constexpr int64_t kChunk = 16;    // input channels per backward work item
constexpr int64_t kGatherChannels = 8;  // planes a gather pass reads for all of a block's points

struct Geometry {
  const Conv2dShape& s;
  int64_t ca, KK, K;  // KK = Kh * Kw taps, K = Ci * KK columns
  explicit Geometry(const Conv2dShape& sh, int64_t split)
      : s(sh), ca(split), KK(sh.Kh * sh.Kw), K(sh.Ci * sh.Kh * sh.Kw) {}
  // The input plane of channel c (the pre-op applies to channels >= pre.first).
  const float* plane(const float* xa, const float* xb, int64_t c) const {
    return c < ca ? xa + c * s.H * s.W : xb + (c - ca) * s.H * s.W;
  }
};

// One channel's taps of a point whose window lies inside the map, with the window's size and
// the pre-op's presence known at compile time: the UNet's last conv is 3 x 3 and gathers
// 2.4M taps a forward (8.4k points x 288), where the run-time loops cost ~7 cycles a tap.
template <int64_t Kh, int64_t Kw, bool Op>
inline void taps_inside(float* dst, const float* src, int64_t W, float sc, float sh) {
  for (int64_t ky = 0; ky < Kh; ++ky)
    for (int64_t kx = 0; kx < Kw; ++kx) {
      const float v = src[ky * W + kx];
      dst[ky * Kw + kx] = Op ? std::max(v * sc + sh, 0.0f) : v;
    }
}

// One point's taps of channels [c0, c1) into dst (Kh * Kw per channel), zero outside the map;
// the pre-op applies to the map's values only (the zero padding stays zero).
void gather_point(float* dst, const float* xa, const float* xb, int64_t r, int64_t q, int64_t c0, int64_t c1,
                  const Geometry& g, const ConvInputPreop& pre) {
  const Conv2dShape& s = g.s;
  const bool inside = r >= 0 && q >= 0 && r + s.Kh <= s.H && q + s.Kw <= s.W;
  for (int64_t c = c0; c < c1; ++c, dst += g.KK) {
    const float* x = g.plane(xa, xb, c);
    const bool op = pre.scale && c >= pre.first;
    const float sc = op ? pre.scale[c - pre.first] : 1.0f, sh = op ? pre.shift[c - pre.first] : 0.0f;
    if (inside && s.Kh == 3 && s.Kw == 3) {  // the common case: no bounds to test
      const float* src = x + r * s.W + q;
      op ? taps_inside<3, 3, true>(dst, src, s.W, sc, sh) : taps_inside<3, 3, false>(dst, src, s.W, sc, sh);
      continue;
    }
    if (inside) {
      const float* src = x + r * s.W + q;
      for (int64_t ky = 0; ky < s.Kh; ++ky)
        for (int64_t kx = 0; kx < s.Kw; ++kx) {
          const float v = src[ky * s.W + kx];
          dst[ky * s.Kw + kx] = op ? std::max(v * sc + sh, 0.0f) : v;
        }
      continue;
    }
    for (int64_t ky = 0; ky < s.Kh; ++ky)
      for (int64_t kx = 0; kx < s.Kw; ++kx) {
        const int64_t y = r + ky, xq = q + kx;
        float v = 0.0f;
        if (y >= 0 && y < s.H && xq >= 0 && xq < s.W) {
          v = x[y * s.W + xq];
          if (op) v = std::max(v * sc + sh, 0.0f);
        }
        dst[ky * s.Kw + kx] = v;
      }
  }
}

// The pre-op over the taps of channels [c0, c1) already gathered raw into a row (KK floats
// per channel from row[0]): one branch-free pass over contiguous floats with per-tap scale and
// shift, where the scalar max of the per-tap path compiles to a compare and a branch on
// SSE2-only builds (mispredicted on ReLU's half-negative inputs). max(v, 0) keeps a NaN.
void preop_row(float* row, const float* sc, const float* sh, int64_t n) {
#pragma omp simd
  for (int64_t j = 0; j < n; ++j) row[j] = std::max(row[j] * sc[j] + sh[j], 0.0f);
}

// Rows p0 .. p0 + B of the im2col matrix of the points in `order`, channels [c0, c1):
// cols[i * ld + (c - c0) * KK + tap] for point order[p0 + i]. Per group of kGatherChannels
// planes, point by point: consecutive points (neighbours in the map, see pixel_order) read the
// same few lines of those planes while they are still in L1. With a pre-op, a point whose 3 x 3
// window lies inside the map is copied raw and the pre-op applied over the block's rows after
// the copies (its taps are all map values); the others apply it tap by tap (padding stays 0).
void gather(float* cols, int64_t ld, const float* xa, const float* xb, const int32_t* pixels, const int32_t* order,
            int64_t p0, int64_t B, int64_t c0, int64_t c1, const Geometry& g, const ConvInputPreop& pre) {
  const Conv2dShape& s = g.s;
  const bool rows_pass = pre.scale && s.Kh == 3 && s.Kw == 3;
  float tap_scale[kGatherChannels * 9], tap_shift[kGatherChannels * 9];
  for (int64_t g0 = c0; g0 < c1; g0 += kGatherChannels) {
    const int64_t g1 = std::min(c1, g0 + kGatherChannels);
    const int64_t o0 = std::max(g0, std::min(g1, pre.first));  // channels [o0, g1) take the pre-op
    const bool pass = rows_pass && o0 < g1;
    if (pass)
      for (int64_t c = o0; c < g1; ++c)
        for (int64_t t = 0; t < 9; ++t)
          tap_scale[(c - o0) * 9 + t] = pre.scale[c - pre.first], tap_shift[(c - o0) * 9 + t] = pre.shift[c - pre.first];
    // The window's top-left (r, q) of block point i, and whether its 3 x 3 window is inside.
    auto corner = [&](int64_t i, int64_t& r, int64_t& q) {
      const int64_t p = order[p0 + i];
      r = pixels[2 * p] - s.pad_h, q = pixels[2 * p + 1] - s.pad_w;
      return r >= 0 && q >= 0 && r + 3 <= s.H && q + 3 <= s.W;
    };
    for (int64_t i = 0; i < B; ++i) {
      int64_t r, q;
      const bool inside = corner(i, r, q);
      float* dst = cols + i * ld + (g0 - c0) * g.KK;
      if (pass && inside) {
        for (int64_t c = g0; c < g1; ++c)
          taps_inside<3, 3, false>(dst + (c - g0) * 9, g.plane(xa, xb, c) + r * s.W + q, s.W, 1.0f, 0.0f);
      } else {
        gather_point(dst, xa, xb, r, q, g0, g1, g, pre);
      }
    }
    if (!pass) continue;
    for (int64_t i = 0; i < B; ++i) {
      int64_t r, q;
      if (corner(i, r, q)) preop_row(cols + i * ld + (o0 - c0) * 9, tap_scale, tap_shift, (g1 - o0) * 9);
    }
  }
}

// The transpose of gather: planes += the columns of channels [c0, c1).
void scatter(float* dxa, float* dxb, const float* cols, int64_t ld, const int32_t* pixels, const int32_t* order,
             int64_t p0, int64_t B, int64_t c0, int64_t c1, const Geometry& g) {
  const Conv2dShape& s = g.s;
  for (int64_t i = 0; i < B; ++i) {
    const int64_t p = order[p0 + i], r = pixels[2 * p] - s.pad_h, q = pixels[2 * p + 1] - s.pad_w;
    const bool inside = r >= 0 && q >= 0 && r + s.Kh <= s.H && q + s.Kw <= s.W;
    const float* src = cols + i * ld;
    for (int64_t c = c0; c < c1; ++c, src += g.KK) {
      float* dx = c < g.ca ? (dxa ? dxa + c * s.H * s.W : nullptr) : (dxb ? dxb + (c - g.ca) * s.H * s.W : nullptr);
      if (!dx) continue;
      if (inside && s.Kh == 3 && s.Kw == 3) {  // the common case, its loops unrolled (same order)
        float* d = dx + r * s.W + q;
        for (int64_t ky = 0; ky < 3; ++ky)
          for (int64_t kx = 0; kx < 3; ++kx) d[ky * s.W + kx] += src[ky * 3 + kx];
        continue;
      }
      for (int64_t ky = 0; ky < s.Kh; ++ky) {
        const int64_t y = r + ky;
        if (!inside && (y < 0 || y >= s.H)) continue;
        for (int64_t kx = 0; kx < s.Kw; ++kx) {
          const int64_t xq = q + kx;
          if (inside || (xq >= 0 && xq < s.W)) dx[y * s.W + xq] += src[ky * s.Kw + kx];
        }
      }
    }
  }
}

// The points in map order (conv2d_at_point_order) in the caller's arena scratch: consecutive
// points of a block are neighbours that read the same lines of each input plane, where points
// in LiDAR scan order or at random would each miss the cache 3 x 3 times per channel.
const int32_t* pixel_order(const int32_t* pixels, int64_t M, int64_t H, int64_t W, Arena& arena) {
  int32_t* order = arena.alloc<int32_t>(static_cast<size_t>(std::max<int64_t>(M, 1)));
  conv2d_at_point_order(order, pixels, M, H, W);
  return order;
}

// dy's rows in that order (so that a block's rows are contiguous for its GEMM).
const float* sorted_rows(const float* dy, const int32_t* order, int64_t M, int64_t Co, Arena& arena) {
  float* out = arena.alloc<float>(static_cast<size_t>(std::max<int64_t>(M * Co, 1)));
  for (int64_t i = 0; i < M; ++i) std::memcpy(out + i * Co, dy + order[i] * Co, sizeof(float) * static_cast<size_t>(Co));
  return out;
}

int64_t blocks(int64_t M) { return (M + kBlock - 1) / kBlock; }
int64_t chunks(int64_t Ci) { return (Ci + kChunk - 1) / kChunk; }
}  // namespace

// Two stable counting sorts (by column, then by row), O(M + H + W): the order by (row, column,
// index) is a total order, so this is exactly what a comparison sort gives, at a tenth of its
// cost (it ran once per conv2d_at call, ~0.3 ms for 8.4k points with std::sort per row).
void conv2d_at_point_order(int32_t* order, const int32_t* pixels, int64_t M, int64_t H, int64_t W) {
  Arena& arena = thread_arena();
  Arena::Scope scope(arena);
  int32_t* start = arena.alloc<int32_t>(static_cast<size_t>(std::max(H, W) + 1));
  int32_t* by_col = arena.alloc<int32_t>(static_cast<size_t>(std::max<int64_t>(M, 1)));
  std::fill(start, start + W + 1, 0);  // pass 1: by column, index order within a column
  for (int64_t m = 0; m < M; ++m) ++start[pixels[2 * m + 1] + 1];
  for (int64_t c = 0; c < W; ++c) start[c + 1] += start[c];
  for (int64_t m = 0; m < M; ++m) by_col[start[pixels[2 * m + 1]]++] = static_cast<int32_t>(m);
  std::fill(start, start + H + 1, 0);  // pass 2: by row, stably
  for (int64_t m = 0; m < M; ++m) ++start[pixels[2 * m] + 1];
  for (int64_t r = 0; r < H; ++r) start[r + 1] += start[r];
  for (int64_t i = 0; i < M; ++i) order[start[pixels[2 * by_col[i]]]++] = by_col[i];
}

void conv2d_at_check(const Conv2dShape& s, int64_t ca, const int32_t* pixels, int64_t M) {
  conv2d_check(s);
  COMAC_CHECK(s.N == 1 && s.stride_h == 1 && s.stride_w == 1, "conv2d_at: one image at stride 1, got ", s.str(),
              " with N = ", s.N);
  conv_parts_check(s, ca, {}, "conv2d_at");
  COMAC_CHECK(M >= 0, "conv2d_at: ", M, " pixels");
  for (int64_t m = 0; m < M; ++m)
    COMAC_CHECK(pixels[2 * m] >= 0 && pixels[2 * m] < s.H && pixels[2 * m + 1] >= 0 && pixels[2 * m + 1] < s.W,
                "conv2d_at: point ", m, " at pixel (", pixels[2 * m], ", ", pixels[2 * m + 1], ") outside the ", s.H,
                " x ", s.W, " map");
}

void conv2d_at_forward(float* y, const float* xa, const float* xb, int64_t ca, const float* w, const float* b,
                       const int32_t* pixels, int64_t M, const Conv2dShape& s, const ConvInputPreop& pre) {
  conv2d_at_check(s, ca, pixels, M);
  const Geometry g(s, ca);
  Arena::Scope outer(thread_arena());
  const int32_t* order = pixel_order(pixels, M, s.H, s.W, thread_arena());
  // Points on one pixel get one output row: the runs of equal pixels are adjacent in map order
  // (LiDAR points share pixels: a quarter of them at the raw image, over a third in a half-size
  // view). run[u] is the first position in `order` of distinct pixel u; rep[u] its point.
  int32_t* run = thread_arena().alloc<int32_t>(static_cast<size_t>(M + 1));
  int32_t* rep = thread_arena().alloc<int32_t>(static_cast<size_t>(std::max<int64_t>(M, 1)));
  int64_t U = 0;
  for (int64_t i = 0; i < M; ++i) {
    const int32_t* p = pixels + 2 * order[i];
    if (i > 0 && p[0] == pixels[2 * order[i - 1]] && p[1] == pixels[2 * order[i - 1] + 1]) continue;
    run[U] = static_cast<int32_t>(i);
    rep[U++] = order[i];
  }
  run[U] = static_cast<int32_t>(M);
  const int64_t nb = blocks(U);
#pragma omp parallel for num_threads(threads_for(U * g.K * s.Co, 1 << 22)) schedule(dynamic, 1)
  for (int64_t blk = 0; blk < nb; ++blk) {
    const int64_t u0 = blk * kBlock, B = std::min(kBlock, U - u0);
    Arena& arena = thread_arena();
    Arena::Scope scope(arena);
    float* cols = arena.alloc<float>(static_cast<size_t>(B * g.K));
    float* yb = arena.alloc<float>(static_cast<size_t>(B * s.Co));
    gather(cols, g.K, xa, xb, pixels, rep, u0, B, 0, s.Ci, g, pre);
    gemm(yb, cols, w, {.M = B, .N = s.Co, .K = g.K, .trans_b = true});
    for (int64_t i = 0; i < B; ++i)
      for (int32_t q = run[u0 + i]; q < run[u0 + i + 1]; ++q) {
        float* dst = y + order[q] * s.Co;
        for (int64_t co = 0; co < s.Co; ++co) dst[co] = yb[i * s.Co + co] + (b ? b[co] : 0.0f);
      }
  }
}

namespace {
// The backward kernels' shared loop: dy's rows in map order (`order`), then per chunk of kChunk input
// channels (one OpenMP work item, writing only its own planes / weight columns) and per point
// block: body(c0, c1, n = (c1 - c0) * KK, scratch [kBlock, n], p0, B, dy rows of the block).
template <class Body>
void over_chunks_and_blocks(const float* dy, int64_t M, const Conv2dShape& s,
                            const Geometry& g, const int32_t* order, Body body) {
  const int64_t nc = chunks(s.Ci), nb = blocks(M);
  const float* dys = sorted_rows(dy, order, M, s.Co, thread_arena());
#pragma omp parallel for num_threads(threads_for(M * g.K * s.Co, 1 << 22)) schedule(dynamic, 1)
  for (int64_t ch = 0; ch < nc; ++ch) {
    const int64_t c0 = ch * kChunk, c1 = std::min(s.Ci, c0 + kChunk), n = (c1 - c0) * g.KK;
    Arena& arena = thread_arena();
    Arena::Scope scope(arena);
    float* scratch = arena.alloc<float>(static_cast<size_t>(kBlock * n));
    for (int64_t blk = 0; blk < nb; ++blk) {
      const int64_t p0 = blk * kBlock, B = std::min(kBlock, M - p0);
      if (!body(c0, c1, n, scratch, p0, B, dys + p0 * s.Co)) break;
    }
  }
}
}  // namespace

void conv2d_at_backward_input(float* dxa, float* dxb, int64_t ca, const float* dy, const float* w,
                              const int32_t* pixels, int64_t M, const Conv2dShape& s) {
  conv2d_at_check(s, ca, pixels, M);
  const Geometry g(s, ca);
  Arena::Scope outer(thread_arena());
  const int32_t* order = pixel_order(pixels, M, s.H, s.W, thread_arena());
  over_chunks_and_blocks(dy, M, s, g, order,
                         [&](int64_t c0, int64_t c1, int64_t n, float* dcols, int64_t p0, int64_t B, const float* dyb) {
                           if ((c1 <= ca && !dxa) || (c0 >= ca && !dxb)) return false;  // nothing to write
                           // dcols [B, n] = dy [B, Co] x w[:, c0 .. c1] (w row-major [Co, K])
                           gemm(dcols, dyb, w + c0 * g.KK, {.M = B, .N = n, .K = s.Co, .ldb = g.K});
                           scatter(dxa, dxb, dcols, n, pixels, order, p0, B, c0, c1, g);
                           return true;
                         });
}

void conv2d_at_backward_weight(float* dw, float* db, const float* dy, const float* xa, const float* xb, int64_t ca,
                               const int32_t* pixels, int64_t M, const Conv2dShape& s, const ConvInputPreop& pre) {
  conv2d_at_check(s, ca, pixels, M);
  const Geometry g(s, ca);
  Arena::Scope outer(thread_arena());
  const int32_t* order = pixel_order(pixels, M, s.H, s.W, thread_arena());
  over_chunks_and_blocks(dy, M, s, g, order,
                         [&](int64_t c0, int64_t c1, int64_t n, float* cols, int64_t p0, int64_t B, const float* dyb) {
                           gather(cols, n, xa, xb, pixels, order, p0, B, c0, c1, g, pre);
                           // dw[:, c0 .. c1] [Co, n] += dy^T [Co, B] x cols [B, n]
                           gemm(dw + c0 * g.KK, dyb, cols,
                                {.M = s.Co, .N = n, .K = B, .trans_a = true, .beta = 1.0f, .lda = s.Co, .ldc = g.K});
                           return true;
                         });
  if (db)
    for (int64_t m = 0; m < M; ++m)
      for (int64_t co = 0; co < s.Co; ++co) db[co] += dy[m * s.Co + co];
}

// ---- references ----

namespace {
double ref_input(const float* xa, const float* xb, const Geometry& g, const ConvInputPreop& pre, int64_t c, int64_t y,
                 int64_t x) {
  if (y < 0 || y >= g.s.H || x < 0 || x >= g.s.W) return 0.0;
  float v = g.plane(xa, xb, c)[y * g.s.W + x];
  if (pre.scale && c >= pre.first) v = std::max(v * pre.scale[c - pre.first] + pre.shift[c - pre.first], 0.0f);
  return v;
}
}  // namespace

void conv2d_at_forward_reference(float* y, const float* xa, const float* xb, int64_t ca, const float* w,
                                 const float* b, const int32_t* pixels, int64_t M, const Conv2dShape& s,
                                 const ConvInputPreop& pre) {
  conv2d_at_check(s, ca, pixels, M);
  const Geometry g(s, ca);
  for (int64_t m = 0; m < M; ++m)
    for (int64_t co = 0; co < s.Co; ++co) {
      double acc = b ? b[co] : 0.0;
      for (int64_t c = 0; c < s.Ci; ++c)
        for (int64_t ky = 0; ky < s.Kh; ++ky)
          for (int64_t kx = 0; kx < s.Kw; ++kx)
            acc += static_cast<double>(w[((co * s.Ci + c) * s.Kh + ky) * s.Kw + kx]) *
                   ref_input(xa, xb, g, pre, c, pixels[2 * m] - s.pad_h + ky, pixels[2 * m + 1] - s.pad_w + kx);
      y[m * s.Co + co] = static_cast<float>(acc);
    }
}

void conv2d_at_backward_input_reference(float* dxa, float* dxb, int64_t ca, const float* dy, const float* w,
                                        const int32_t* pixels, int64_t M, const Conv2dShape& s) {
  conv2d_at_check(s, ca, pixels, M);
  for (int64_t c = 0; c < s.Ci; ++c) {
    float* dx = c < ca ? (dxa ? dxa + c * s.H * s.W : nullptr) : (dxb ? dxb + (c - ca) * s.H * s.W : nullptr);
    if (!dx) continue;
    for (int64_t yy = 0; yy < s.H; ++yy)
      for (int64_t xx = 0; xx < s.W; ++xx) {
        double acc = 0.0;
        for (int64_t m = 0; m < M; ++m) {
          const int64_t ky = yy - pixels[2 * m] + s.pad_h, kx = xx - pixels[2 * m + 1] + s.pad_w;
          if (ky < 0 || ky >= s.Kh || kx < 0 || kx >= s.Kw) continue;
          for (int64_t co = 0; co < s.Co; ++co)
            acc += static_cast<double>(dy[m * s.Co + co]) * w[((co * s.Ci + c) * s.Kh + ky) * s.Kw + kx];
        }
        dx[yy * s.W + xx] += static_cast<float>(acc);
      }
  }
}

void conv2d_at_backward_weight_reference(float* dw, float* db, const float* dy, const float* xa, const float* xb,
                                         int64_t ca, const int32_t* pixels, int64_t M, const Conv2dShape& s,
                                         const ConvInputPreop& pre) {
  conv2d_at_check(s, ca, pixels, M);
  const Geometry g(s, ca);
  for (int64_t co = 0; co < s.Co; ++co) {
    for (int64_t c = 0; c < s.Ci; ++c)
      for (int64_t ky = 0; ky < s.Kh; ++ky)
        for (int64_t kx = 0; kx < s.Kw; ++kx) {
          double acc = 0.0;
          for (int64_t m = 0; m < M; ++m)
            acc += static_cast<double>(dy[m * s.Co + co]) *
                   ref_input(xa, xb, g, pre, c, pixels[2 * m] - s.pad_h + ky, pixels[2 * m + 1] - s.pad_w + kx);
          dw[((co * s.Ci + c) * s.Kh + ky) * s.Kw + kx] += static_cast<float>(acc);
        }
    if (db) {
      double acc = 0.0;
      for (int64_t m = 0; m < M; ++m) acc += dy[m * s.Co + co];
      db[co] += static_cast<float>(acc);
    }
  }
}

}  // namespace comac::kernels
