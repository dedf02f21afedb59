#include "kernels/conv_transpose2d.h"

#include <algorithm>

#include "kernels/conv_common.h"
#include "kernels/gemm.h"
#include "tensor/arena.h"
#include "tensor/error.h"
#include "tensor/threads.h"
#include "tensor/work_counter.h"

namespace comac::kernels {

namespace {

// 2 FLOPs per multiply-add (2x2 taps per input pixel and channel pair), the bias's adds not
// counted; bytes: the two arrays read and the one written (twice when accumulated).
work::Work pass_work(const ConvTranspose2dShape& s, int64_t floats) {
  return work::contraction(s.N * s.H * s.W * s.Ci * s.Co * 4, work::kFloat * floats);
}
constexpr int64_t kTapBudget = 64 * 1024;  // floats of the band's [4 Co, P] tap matrix (256 KB)
constexpr int64_t kMinPixels = 128;        // input pixels per band at least (GEMM width)
constexpr int64_t kGroups = 8;             // weight gradient partial sums
constexpr int64_t kPartialBudget = 4 << 20;  // floats of all partials together (16 MB)

struct Band {
  int64_t n, h0, h1;
};
Band band_of(const ConvTranspose2dShape& s, const ConvTranspose2dTiling& t, int64_t i) {
  const int64_t n = i / t.bands, h0 = (i % t.bands) * t.rows;
  return {n, h0, std::min(s.H, h0 + t.rows)};
}

// fn(band, P, z) for every band of every image (P its input pixels), over the team; z is the
// thread's scratch for the band's tap matrix [4 Co, P].
template <class Fn>
void for_each_band(const ConvTranspose2dShape& s, const ConvTranspose2dTiling& t, const Fn& fn) {
  for_each_item_with_scratch(s.N * t.bands, 4 * s.Co * t.rows * s.W, [&](int64_t i, float* z) {
    const Band bd = band_of(s, t, i);
    fn(bd, (bd.h1 - bd.h0) * s.W, z);
  });
}

// The tap matrix z[(co * 2 + a) * 2 + b][(h - h0) * W + w] <-> y[n, co, 2h + a, 2w + b].
// interleave: y = z + bias; deinterleave: z = y.
void interleave(float* y_n, const float* z, const float* bias, const ConvTranspose2dShape& s, const Band& bd) {
  const int64_t P = (bd.h1 - bd.h0) * s.W, Wo = s.Wo();
  for (int64_t co = 0; co < s.Co; ++co) {
    const float bv = bias ? bias[co] : 0.0f;
    for (int64_t h = bd.h0; h < bd.h1; ++h)
      for (int64_t a = 0; a < 2; ++a) {
        float* out = y_n + (co * s.Ho() + 2 * h + a) * Wo;
        const float* z0 = z + (co * 4 + a * 2) * P + (h - bd.h0) * s.W;
        const float* z1 = z0 + P;
        for (int64_t w = 0; w < s.W; ++w) {
          out[2 * w] = z0[w] + bv;
          out[2 * w + 1] = z1[w] + bv;
        }
      }
  }
}
void deinterleave(float* z, const float* y_n, const ConvTranspose2dShape& s, const Band& bd) {
  const int64_t P = (bd.h1 - bd.h0) * s.W, Wo = s.Wo();
  for (int64_t co = 0; co < s.Co; ++co)
    for (int64_t h = bd.h0; h < bd.h1; ++h)
      for (int64_t a = 0; a < 2; ++a) {
        const float* in = y_n + (co * s.Ho() + 2 * h + a) * Wo;
        float* z0 = z + (co * 4 + a * 2) * P + (h - bd.h0) * s.W;
        float* z1 = z0 + P;
        for (int64_t w = 0; w < s.W; ++w) {
          z0[w] = in[2 * w];
          z1[w] = in[2 * w + 1];
        }
      }
}
}  // namespace

ConvTranspose2dTiling conv_transpose2d_tiling(const ConvTranspose2dShape& s) {
  ConvTranspose2dTiling t;
  int64_t rows = std::max<int64_t>(1, kTapBudget / (4 * s.Co * s.W));
  rows = std::min(s.H, std::max(rows, ceil_div(kMinPixels, s.W)));
  t.rows = balanced_block(s.H, rows);
  t.bands = ceil_div(s.H, t.rows);
  const int64_t by_memory = std::max<int64_t>(1, kPartialBudget / (s.Ci * 4 * s.Co));
  t.groups = std::clamp<int64_t>(std::min(kGroups, by_memory), 1, s.N * t.bands);
  return t;
}

// Forward: per (image, band of input rows), z[4 Co, P] = w[Ci, 4 Co]^T x_band[Ci, P], then
// interleaved into y with the bias. Bands write disjoint output rows.
void conv_transpose2d_forward(float* y, const float* x, const float* w, const float* bias,
                              const ConvTranspose2dShape& s) {
  conv_transpose2d_check(s);
  work::Count counted(pass_work(s, s.x_numel() + s.w_numel() + (bias ? s.Co : 0) + s.y_numel()));
  const ConvTranspose2dTiling t = conv_transpose2d_tiling(s);
  const int64_t HW = s.H * s.W, M = 4 * s.Co;
  for_each_band(s, t, [&](const Band& bd, int64_t P, float* z) {
    gemm(z, w, x + bd.n * s.Ci * HW + bd.h0 * s.W, {.M = M, .N = P, .K = s.Ci, .trans_a = true, .ldb = HW});
    interleave(y + bd.n * s.Co * s.Ho() * s.Wo(), z, bias, s, bd);
  });
}

// Input gradient: per band, dz = the band's taps of dy, dx_band += w[Ci, 4 Co] dz[4 Co, P].
void conv_transpose2d_backward_input(float* dx, const float* dy, const float* w, const ConvTranspose2dShape& s) {
  conv_transpose2d_check(s);
  work::Count counted(pass_work(s, s.y_numel() + s.w_numel() + 2 * s.x_numel()));
  const ConvTranspose2dTiling t = conv_transpose2d_tiling(s);
  const int64_t HW = s.H * s.W, M = 4 * s.Co;
  for_each_band(s, t, [&](const Band& bd, int64_t P, float* dz) {
    deinterleave(dz, dy + bd.n * s.Co * s.Ho() * s.Wo(), s, bd);
    gemm(dx + bd.n * s.Ci * HW + bd.h0 * s.W, w, dz, {.M = s.Ci, .N = P, .K = M, .beta = 1.0f, .ldc = HW});
  });
}

// Weight gradient: dw[Ci, 4 Co] = sum over bands of x_band[Ci, P] dz[4 Co, P]^T; the bands are
// cut into t.groups runs with their own partials, added in run order (fixed at any thread count).
void conv_transpose2d_backward_weight(float* dw, float* dbias, const float* dy, const float* x,
                                      const ConvTranspose2dShape& s) {
  conv_transpose2d_check(s);
  work::Count counted(pass_work(s, s.y_numel() + s.x_numel() + 2 * s.w_numel() + (dbias ? 2 * s.Co : 0)));
  const ConvTranspose2dTiling t = conv_transpose2d_tiling(s);
  const int64_t HW = s.H * s.W, M = 4 * s.Co, wsize = s.Ci * M, G = t.groups, total = s.N * t.bands;
  Arena& arena = thread_arena();
  Arena::Scope outer(arena);
  float* partial = G > 1 ? arena.alloc<float>(static_cast<size_t>(G * wsize)) : nullptr;
#pragma omp parallel for num_threads(comac::num_threads()) schedule(dynamic, 1)
  for (int64_t g = 0; g < G; ++g) {
    float* dst = G > 1 ? partial + g * wsize : dw;
    float beta = G > 1 ? 0.0f : 1.0f;
    Arena& ta = thread_arena();
    for (int64_t i = g * total / G; i < (g + 1) * total / G; ++i) {
      const Band bd = band_of(s, t, i);
      const int64_t P = (bd.h1 - bd.h0) * s.W;
      Arena::Scope scope(ta);
      float* dz = ta.alloc<float>(static_cast<size_t>(M * P));
      deinterleave(dz, dy + bd.n * s.Co * s.Ho() * s.Wo(), s, bd);
      gemm(dst, x + bd.n * s.Ci * HW + bd.h0 * s.W, dz,
           {.M = s.Ci, .N = M, .K = P, .trans_b = true, .beta = beta, .lda = HW});
      beta = 1.0f;
    }
  }
  if (G > 1) add_partials_in_order(dw, partial, G, wsize);
  if (dbias) add_channel_sums(dbias, dy, s.N, s.Co, s.Ho() * s.Wo());
}

// ---- references: direct loops, double accumulation ---------------------------------------

void conv_transpose2d_forward_reference(float* y, const float* x, const float* w, const float* bias,
                                        const ConvTranspose2dShape& s) {
  conv_transpose2d_check(s);
  for (int64_t n = 0; n < s.N; ++n)
    for (int64_t co = 0; co < s.Co; ++co)
      for (int64_t oh = 0; oh < s.Ho(); ++oh)
        for (int64_t ow = 0; ow < s.Wo(); ++ow) {
          const int64_t h = oh / 2, a = oh % 2, wi = ow / 2, b = ow % 2;
          double acc = bias ? bias[co] : 0.0;
          for (int64_t ci = 0; ci < s.Ci; ++ci)
            acc += static_cast<double>(x[((n * s.Ci + ci) * s.H + h) * s.W + wi]) * w[((ci * s.Co + co) * 2 + a) * 2 + b];
          y[((n * s.Co + co) * s.Ho() + oh) * s.Wo() + ow] = static_cast<float>(acc);
        }
}

void conv_transpose2d_backward_input_reference(float* dx, const float* dy, const float* w,
                                               const ConvTranspose2dShape& s) {
  conv_transpose2d_check(s);
  for (int64_t n = 0; n < s.N; ++n)
    for (int64_t ci = 0; ci < s.Ci; ++ci)
      for (int64_t h = 0; h < s.H; ++h)
        for (int64_t wi = 0; wi < s.W; ++wi) {
          double acc = 0.0;
          for (int64_t co = 0; co < s.Co; ++co)
            for (int64_t a = 0; a < 2; ++a)
              for (int64_t b = 0; b < 2; ++b)
                acc += static_cast<double>(dy[((n * s.Co + co) * s.Ho() + 2 * h + a) * s.Wo() + 2 * wi + b]) *
                       w[((ci * s.Co + co) * 2 + a) * 2 + b];
          float& d = dx[((n * s.Ci + ci) * s.H + h) * s.W + wi];
          d = static_cast<float>(d + acc);
        }
}

void conv_transpose2d_backward_weight_reference(float* dw, float* dbias, const float* dy, const float* x,
                                                const ConvTranspose2dShape& s) {
  conv_transpose2d_check(s);
  for (int64_t ci = 0; ci < s.Ci; ++ci)
    for (int64_t co = 0; co < s.Co; ++co)
      for (int64_t a = 0; a < 2; ++a)
        for (int64_t b = 0; b < 2; ++b) {
          double acc = 0.0;
          for (int64_t n = 0; n < s.N; ++n)
            for (int64_t h = 0; h < s.H; ++h)
              for (int64_t wi = 0; wi < s.W; ++wi)
                acc += static_cast<double>(x[((n * s.Ci + ci) * s.H + h) * s.W + wi]) *
                       dy[((n * s.Co + co) * s.Ho() + 2 * h + a) * s.Wo() + 2 * wi + b];
          float& d = dw[((ci * s.Co + co) * 2 + a) * 2 + b];
          d = static_cast<float>(d + acc);
        }
  if (dbias)
    for (int64_t co = 0; co < s.Co; ++co) {
      double acc = 0.0;
      for (int64_t n = 0; n < s.N; ++n)
        for (int64_t p = 0; p < s.Ho() * s.Wo(); ++p) acc += dy[(n * s.Co + co) * s.Ho() * s.Wo() + p];
      dbias[co] = static_cast<float>(dbias[co] + acc);
    }
}

}  // namespace comac::kernels
