#include "kernels/conv2d_at.h"

#include <algorithm>
#include <cstring>

#include "kernels/gemm.h"
#include "tensor/arena.h"
#include "tensor/error.h"
#include "tensor/threads.h"

namespace comac::kernels {

namespace {
constexpr int64_t kBlock = 64;     // distinct pixels per GEMM block (their im2col rows stay in L2)
constexpr int64_t kBandRows = 16;  // map rows per band: the unit of work and of channels-last scratch

struct Geometry {
  const Conv2dShape& s;
  int64_t ca, KK, K;  // KK = Kh * Kw taps, K = Ci * KK columns
  int64_t Wp, RW;     // padded width W + Kw - 1; RW = Kw * Ci floats of a window row
  int64_t xblock;     // map columns per transpose block: 4096 floats of cells (16 KB, in L1)
  explicit Geometry(const Conv2dShape& sh, int64_t split)
      : s(sh), ca(split), KK(sh.Kh * sh.Kw), K(sh.Ci * sh.Kh * sh.Kw), Wp(sh.W + sh.Kw - 1), RW(sh.Kw * sh.Ci),
        xblock(std::max<int64_t>(8, 4096 / sh.Ci)) {}
  // The input plane of channel c (the pre-op applies to channels >= pre.first).
  const float* plane(const float* xa, const float* xb, int64_t c) const {
    return c < ca ? xa + c * s.H * s.W : xb + (c - ca) * s.H * s.W;
  }
  int64_t bands() const { return (s.H + kBandRows - 1) / kBandRows; }
};

// The distinct pixels of the points, in map order (conv2d_at_point_order): points on one pixel
// share its output row and its im2col row (LiDAR points share pixels: a quarter of them at the
// raw image, over a third in a half-size view). Pixel u is rc[2u], rc[2u + 1]; its points are
// order[run[u]] .. order[run[u + 1] - 1]; row_start[r] is the first pixel on a row >= r.
struct Distinct {
  const int32_t* order;
  int32_t* run;
  int32_t* rc;
  int32_t* row_start;
  int64_t U;
};

Distinct distinct_pixels(const int32_t* pixels, int64_t M, int64_t H, int64_t W, Arena& arena) {
  Distinct d{};
  int32_t* order = arena.alloc<int32_t>(static_cast<size_t>(std::max<int64_t>(M, 1)));
  conv2d_at_point_order(order, pixels, M, H, W);
  d.order = order;
  d.run = arena.alloc<int32_t>(static_cast<size_t>(M + 1));
  d.rc = arena.alloc<int32_t>(static_cast<size_t>(2 * std::max<int64_t>(M, 1)));
  d.row_start = arena.alloc<int32_t>(static_cast<size_t>(H + 1));
  for (int64_t i = 0; i < M; ++i) {
    const int32_t* p = pixels + 2 * order[i];
    if (d.U > 0 && p[0] == d.rc[2 * d.U - 2] && p[1] == d.rc[2 * d.U - 1]) continue;
    d.run[d.U] = static_cast<int32_t>(i);
    d.rc[2 * d.U] = p[0], d.rc[2 * d.U + 1] = p[1];
    ++d.U;
  }
  d.run[d.U] = static_cast<int32_t>(M);
  int64_t u = 0;
  for (int64_t r = 0; r <= H; ++r) {
    while (u < d.U && d.rc[2 * u] < r) ++u;
    d.row_start[r] = static_cast<int32_t>(u);
  }
  return d;
}

// w [Co, Ci, Kh, Kw] as wt [Co, Kh, Kw, Ci]: the column order of a channels-last window.
const float* channels_last_weights(const float* w, const Geometry& g, Arena& arena) {
  const Conv2dShape& s = g.s;
  float* wt = arena.alloc<float>(static_cast<size_t>(s.Co * g.K));
  for (int64_t co = 0; co < s.Co; ++co)
    for (int64_t c = 0; c < s.Ci; ++c)
      for (int64_t t = 0; t < g.KK; ++t) wt[co * g.K + t * s.Ci + c] = w[(co * s.Ci + c) * g.KK + t];
  return wt;
}

// A band of the input channels-last on the zero-padded grid: padded row Y, column X holds the
// Ci values of input pixel (Y - pad_h, X - pad_w), the pre-op applied (channels >= first), or
// zeros off the map. The window of the point at pixel (r, q) is padded rows r .. r + Kh - 1 and
// columns q .. q + Kw - 1: per row RW = Kw * Ci contiguous floats in the order [kx][c], so a
// point's im2col row is Kh copies, where the planes took Ci * Kh * Kw scattered loads. The band
// holds padded rows [Y0, Y1).
struct Band {
  float* data;
  int64_t Y0;
  const Geometry* g;
  const float* window_row(int32_t r, int32_t q, int64_t ky) const {
    return data + ((r + ky - Y0) * g->Wp + q) * g->s.Ci;
  }
};

Band channels_last_band(const float* xa, const float* xb, const ConvInputPreop& pre, int64_t Y0, int64_t Y1,
                        const Geometry& g, Arena& arena) {
  const Conv2dShape& s = g.s;
  const int64_t Ci = s.Ci, cell_row = g.Wp * Ci;
  Band band{arena.alloc<float>(static_cast<size_t>((Y1 - Y0) * cell_row)), Y0, &g};
  for (int64_t Y = Y0; Y < Y1; ++Y) {
    float* out = band.data + (Y - Y0) * cell_row;
    const int64_t y = Y - s.pad_h;
    if (y < 0 || y >= s.H) {
      std::fill(out, out + cell_row, 0.0f);
      continue;
    }
    // Map columns x in [0, xa1) land on padded columns x + pad_w inside [0, Wp).
    const int64_t xa0 = 0, xa1 = std::min<int64_t>(s.W, g.Wp - s.pad_w);
    std::fill(out, out + (xa0 + s.pad_w) * Ci, 0.0f);
    std::fill(out + (xa1 + s.pad_w) * Ci, out + cell_row, 0.0f);
    // By blocks of columns whose cells stay in L1 while every plane writes its value into them.
    for (int64_t xb0 = xa0; xb0 < xa1; xb0 += g.xblock) {
      const int64_t xb1 = std::min(xa1, xb0 + g.xblock);
      for (int64_t c = 0; c < Ci; ++c) {
        const float* src = g.plane(xa, xb, c) + y * s.W;
        float* dst = out + s.pad_w * Ci + c;
        for (int64_t x = xb0; x < xb1; ++x) dst[x * Ci] = src[x];
      }
    }
    if (!pre.scale) continue;
    // max(v, 0) keeps a NaN; contiguous channels, so the pass vectorises
    const int64_t n = Ci - pre.first;
    for (int64_t x = xa0; x < xa1; ++x) {
      float* cell = out + (x + s.pad_w) * Ci + pre.first;
#pragma omp simd
      for (int64_t j = 0; j < n; ++j) cell[j] = std::max(cell[j] * pre.scale[j] + pre.shift[j], 0.0f);
    }
  }
  return band;
}

// Rows [u0, u0 + B) of the im2col matrix of the distinct pixels, columns [k0, k1) of the
// channels-last order [ky][kx][c], from the band (ld floats a row).
void gather_rows(float* cols, int64_t ld, const Band& band, const Distinct& d, int64_t u0, int64_t B, int64_t k0,
                 int64_t k1) {
  const int64_t RW = band.g->RW;
  for (int64_t i = 0; i < B; ++i) {
    const int32_t r = d.rc[2 * (u0 + i)], q = d.rc[2 * (u0 + i) + 1];
    float* dst = cols + i * ld;
    for (int64_t k = k0; k < k1;) {
      const int64_t ky = k / RW, j = k - ky * RW, n = std::min(k1 - k, RW - j);
      std::memcpy(dst, band.window_row(r, q, ky) + j, sizeof(float) * static_cast<size_t>(n));
      dst += n, k += n;
    }
  }
}

// The padded rows a band of map rows [r0, r1) reads: [r0, r1 + Kh - 1).
int64_t band_first_row(int64_t b) { return b * kBandRows; }
int64_t band_end_row(int64_t b, const Geometry& g) {
  return std::min(g.s.H, (b + 1) * kBandRows) + g.s.Kh - 1;
}

// dy summed over each distinct pixel's points, in map order: [U, Co].
const float* distinct_grad_rows(const float* dy, const Distinct& d, int64_t Co, Arena& arena) {
  float* out = arena.alloc<float>(static_cast<size_t>(std::max<int64_t>(d.U * Co, 1)));
  for (int64_t u = 0; u < d.U; ++u) {
    float* o = out + u * Co;
    std::memcpy(o, dy + d.order[d.run[u]] * Co, sizeof(float) * static_cast<size_t>(Co));
    for (int32_t q = d.run[u] + 1; q < d.run[u + 1]; ++q)
      for (int64_t co = 0; co < Co; ++co) o[co] += dy[d.order[q] * Co + co];
  }
  return out;
}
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
  const Distinct d = distinct_pixels(pixels, M, s.H, s.W, thread_arena());
  const float* wt = channels_last_weights(w, g, thread_arena());
  const int64_t nb = g.bands();
#pragma omp parallel for num_threads(threads_for(d.U * g.K * s.Co, 1 << 22)) schedule(dynamic, 1)
  for (int64_t band = 0; band < nb; ++band) {
    const int64_t r0 = band_first_row(band), uA = d.row_start[r0], uB = d.row_start[std::min(s.H, r0 + kBandRows)];
    if (uA == uB) continue;
    Arena& arena = thread_arena();
    Arena::Scope scope(arena);
    const Band bd = channels_last_band(xa, xb, pre, r0, band_end_row(band, g), g, arena);
    float* cols = arena.alloc<float>(static_cast<size_t>(kBlock * g.K));
    float* yb = arena.alloc<float>(static_cast<size_t>(kBlock * s.Co));
    for (int64_t u0 = uA; u0 < uB; u0 += kBlock) {
      const int64_t B = std::min(kBlock, uB - u0);
      gather_rows(cols, g.K, bd, d, u0, B, 0, g.K);
      gemm(yb, cols, wt, {.M = B, .N = s.Co, .K = g.K, .trans_b = true});
      for (int64_t i = 0; i < B; ++i)
        for (int32_t q = d.run[u0 + i]; q < d.run[u0 + i + 1]; ++q) {
          float* dst = y + d.order[q] * s.Co;
          for (int64_t co = 0; co < s.Co; ++co) dst[co] = yb[i * s.Co + co] + (b ? b[co] : 0.0f);
        }
    }
  }
}

// Per band of map rows y in [y0, y1): the pixels whose windows reach those rows (padded row
// Y = y + pad_h, so pixel rows Y - Kh + 1 .. Y) get their im2col gradients dcols = dy x wt, which
// are added row by row into a channels-last row and transposed into the planes. Each band owns
// its rows of dx; every sum runs in a fixed order (ky, then map order): the same bits at any
// thread count.
void conv2d_at_backward_input(float* dxa, float* dxb, int64_t ca, const float* dy, const float* w,
                              const int32_t* pixels, int64_t M, const Conv2dShape& s) {
  conv2d_at_check(s, ca, pixels, M);
  if (M == 0 || (!dxa && !dxb)) return;
  const Geometry g(s, ca);
  Arena::Scope outer(thread_arena());
  const Distinct d = distinct_pixels(pixels, M, s.H, s.W, thread_arena());
  const float* wt = channels_last_weights(w, g, thread_arena());
  const float* dyu = distinct_grad_rows(dy, d, s.Co, thread_arena());
  const int64_t nb = g.bands(), Ci = s.Ci;
#pragma omp parallel for num_threads(threads_for(d.U * g.K * s.Co, 1 << 22)) schedule(dynamic, 1)
  for (int64_t band = 0; band < nb; ++band) {
    const int64_t y0 = band_first_row(band), y1 = std::min(s.H, y0 + kBandRows);
    const int64_t ra = std::clamp<int64_t>(y0 + s.pad_h - s.Kh + 1, 0, s.H);
    const int64_t rb = std::clamp<int64_t>(y1 - 1 + s.pad_h + 1, 0, s.H);
    const int64_t uA = d.row_start[ra], uB = d.row_start[rb];
    if (uA == uB) continue;
    Arena& arena = thread_arena();
    Arena::Scope scope(arena);
    float* dcols = arena.alloc<float>(static_cast<size_t>((uB - uA) * g.K));
    gemm(dcols, dyu + uA * s.Co, wt, {.M = uB - uA, .N = g.K, .K = s.Co});
    float* row = arena.alloc<float>(static_cast<size_t>(g.Wp * Ci));
    for (int64_t yy = y0; yy < y1; ++yy) {
      const int64_t Y = yy + s.pad_h;
      std::fill(row, row + g.Wp * Ci, 0.0f);
      bool any = false;
      for (int64_t ky = 0; ky < s.Kh; ++ky) {
        const int64_t r = Y - ky;
        if (r < 0 || r >= s.H) continue;
        for (int64_t u = d.row_start[r]; u < d.row_start[r + 1]; ++u) {
          const float* src = dcols + (u - uA) * g.K + ky * g.RW;
          float* dst = row + d.rc[2 * u + 1] * Ci;
          for (int64_t j = 0; j < g.RW; ++j) dst[j] += src[j];
          any = true;
        }
      }
      if (!any) continue;
      // padded column X = x + pad_w; columns off the map are dropped (zero padding)
      const int64_t x0 = 0, x1 = std::min<int64_t>(s.W, g.Wp - s.pad_w);
      for (int64_t xb0 = x0; xb0 < x1; xb0 += g.xblock) {  // by blocks of cells that stay in L1
        const int64_t xb1 = std::min(x1, xb0 + g.xblock);
        for (int64_t c = 0; c < Ci; ++c) {
          float* dx = c < ca ? (dxa ? dxa + c * s.H * s.W : nullptr) : (dxb ? dxb + (c - ca) * s.H * s.W : nullptr);
          if (!dx) continue;
          float* drow = dx + yy * s.W;
          const float* src = row + s.pad_w * Ci + c;
          for (int64_t x = xb0; x < xb1; ++x) drow[x] += src[x * Ci];
        }
      }
    }
  }
}

// Per band of map rows (the pixels on them), a partial dwt [Co, K] = dy^T x im2col rows; the
// partials are added in band order (the same bits at any thread count), then dw += wt's
// transpose back to [Co, Ci, Kh, Kw].
void conv2d_at_backward_weight(float* dw, float* db, const float* dy, const float* xa, const float* xb, int64_t ca,
                               const int32_t* pixels, int64_t M, const Conv2dShape& s, const ConvInputPreop& pre) {
  conv2d_at_check(s, ca, pixels, M);
  const Geometry g(s, ca);
  Arena::Scope outer(thread_arena());
  const Distinct d = distinct_pixels(pixels, M, s.H, s.W, thread_arena());
  const float* dyu = distinct_grad_rows(dy, d, s.Co, thread_arena());
  const int64_t nb = g.bands(), CK = s.Co * g.K;
  float* part = thread_arena().alloc<float>(static_cast<size_t>(nb * CK));
#pragma omp parallel for num_threads(threads_for(d.U * g.K * s.Co, 1 << 22)) schedule(dynamic, 1)
  for (int64_t band = 0; band < nb; ++band) {
    const int64_t r0 = band_first_row(band), uA = d.row_start[r0], uB = d.row_start[std::min(s.H, r0 + kBandRows)];
    float* pb = part + band * CK;
    std::fill(pb, pb + CK, 0.0f);
    if (uA == uB) continue;
    Arena& arena = thread_arena();
    Arena::Scope scope(arena);
    const Band bd = channels_last_band(xa, xb, pre, r0, band_end_row(band, g), g, arena);
    float* cols = arena.alloc<float>(static_cast<size_t>(kBlock * g.K));
    for (int64_t u0 = uA; u0 < uB; u0 += kBlock) {
      const int64_t B = std::min(kBlock, uB - u0);
      gather_rows(cols, g.K, bd, d, u0, B, 0, g.K);
      // pb [Co, K] += dy^T [Co, B] x cols [B, K]
      gemm(pb, dyu + u0 * s.Co, cols, {.M = s.Co, .N = g.K, .K = B, .trans_a = true, .beta = 1.0f, .lda = s.Co});
    }
  }
  for (int64_t band = 1; band < nb; ++band)
    for (int64_t i = 0; i < CK; ++i) part[i] += part[band * CK + i];
  for (int64_t co = 0; co < s.Co; ++co)
    for (int64_t c = 0; c < s.Ci; ++c)
      for (int64_t t = 0; t < g.KK; ++t) dw[(co * s.Ci + c) * g.KK + t] += part[co * g.K + t * s.Ci + c];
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
