#include "kernels/pool.h"

#include <algorithm>
#include <cmath>

#include "tensor/error.h"
#include "tensor/threads.h"

namespace comac::kernels {

namespace {
// Below this many elements of work a parallel region costs more than it saves.
constexpr int64_t kParallelMin = 32768;
}  // namespace

namespace {
// The window update shared by the fast and the reference kernels: a strictly larger value
// replaces the best (first max wins ties); the first NaN replaces a non-NaN best and stays.
inline void take(float v, int32_t i, float& best, int32_t& arg) {
  if (v > best || (v != v && best == best)) {
    best = v;
    arg = i;
  }
}

// One output row of one plane. Rows [r0, r1) of the input are inside the image; for the
// columns, the interior outputs (window fully inside) take a loop of compile-time length KW
// (0: the runtime kw), the border ones a clipped loop.
template <int KW>
void pool_row(float* y, int32_t* am, const float* x, int64_t r0, int64_t r1, const PoolDims& d) {
  const int64_t Wo = d.out_w(), W = d.W, kw = KW > 0 ? KW : d.kw;
  for (int64_t ow = 0; ow < Wo; ++ow) {
    const int64_t c0 = ow * d.sw - d.pw;
    const int64_t lo = std::max<int64_t>(c0, 0), hi = std::min<int64_t>(c0 + kw, W);
    float best = -INFINITY;
    int32_t arg = static_cast<int32_t>(r0 * W + lo);
    if (lo == c0 && hi == c0 + kw) {
      for (int64_t r = r0; r < r1; ++r) {
        const float* xr = x + r * W + c0;
        for (int64_t j = 0; j < kw; ++j) take(xr[j], static_cast<int32_t>(r * W + c0 + j), best, arg);
      }
    } else {
      for (int64_t r = r0; r < r1; ++r)
        for (int64_t c = lo; c < hi; ++c) take(x[r * W + c], static_cast<int32_t>(r * W + c), best, arg);
    }
    y[ow] = best;
    am[ow] = arg;
  }
}
}  // namespace

void check_pool_dims(const PoolDims& d) {
  COMAC_CHECK(d.N >= 1 && d.C >= 1 && d.H >= 1 && d.W >= 1, "max_pool2d: input [", d.N, ", ", d.C, ", ", d.H,
              ", ", d.W, "] is empty");
  COMAC_CHECK(d.kh >= 1 && d.kw >= 1 && d.sh >= 1 && d.sw >= 1, "max_pool2d: kernel ", d.kh, "x", d.kw,
              " stride ", d.sh, "x", d.sw, " must be positive");
  COMAC_CHECK(d.ph >= 0 && d.pw >= 0 && 2 * d.ph <= d.kh && 2 * d.pw <= d.kw, "max_pool2d: padding ", d.ph, "x",
              d.pw, " must be at most half the kernel ", d.kh, "x", d.kw);
  COMAC_CHECK(d.H + 2 * d.ph >= d.kh && d.W + 2 * d.pw >= d.kw, "max_pool2d: input ", d.H, "x", d.W,
              " with padding ", d.ph, "x", d.pw, " is smaller than the kernel ", d.kh, "x", d.kw);
  COMAC_CHECK(d.H * d.W <= INT32_MAX, "max_pool2d: plane ", d.H, "x", d.W, " too large for int32 indices");
}

// Parallel over (plane, output row): no two iterations write the same output, so the result
// does not depend on the thread count.
void max_pool2d_forward(float* y, int32_t* argmax, const float* x, const PoolDims& d) {
  check_pool_dims(d);
  const int64_t Ho = d.out_h(), Wo = d.out_w(), planes = d.N * d.C, HW = d.H * d.W;
  const bool k3 = d.kw == 3;
#pragma omp parallel for num_threads(comac::num_threads()) schedule(static) if (planes * Ho * Wo * d.kh * d.kw > kParallelMin)
  for (int64_t t = 0; t < planes * Ho; ++t) {
    const int64_t pl = t / Ho, oh = t % Ho;
    const int64_t r0 = oh * d.sh - d.ph;
    const int64_t lo = std::max<int64_t>(r0, 0), hi = std::min<int64_t>(r0 + d.kh, d.H);
    float* yr = y + t * Wo;
    int32_t* ar = argmax + t * Wo;
    if (k3)
      pool_row<3>(yr, ar, x + pl * HW, lo, hi, d);
    else
      pool_row<0>(yr, ar, x + pl * HW, lo, hi, d);
  }
}

// Parallel over planes (windows overlap inside a plane); within a plane the outputs add in
// order, so the sums are the same at any thread count.
void max_pool2d_backward(float* dx, const float* dy, const int32_t* argmax, const PoolDims& d) {
  const int64_t planes = d.N * d.C, HW = d.H * d.W, HWo = d.out_h() * d.out_w();
#pragma omp parallel for num_threads(comac::num_threads()) schedule(static) if (planes * HW > kParallelMin)
  for (int64_t pl = 0; pl < planes; ++pl) {
    float* g = dx + pl * HW;
    const float* gy = dy + pl * HWo;
    const int32_t* a = argmax + pl * HWo;
    for (int64_t o = 0; o < HWo; ++o) g[a[o]] += gy[o];
  }
}

void max_pool2d_forward_reference(float* y, int32_t* argmax, const float* x, const PoolDims& d) {
  check_pool_dims(d);
  const int64_t Ho = d.out_h(), Wo = d.out_w();
  for (int64_t pl = 0; pl < d.N * d.C; ++pl)
    for (int64_t oh = 0; oh < Ho; ++oh)
      for (int64_t ow = 0; ow < Wo; ++ow) {
        float best = -INFINITY;
        int32_t arg = -1;
        for (int64_t i = 0; i < d.kh; ++i)
          for (int64_t j = 0; j < d.kw; ++j) {
            const int64_t h = oh * d.sh - d.ph + i, w = ow * d.sw - d.pw + j;
            if (h < 0 || h >= d.H || w < 0 || w >= d.W) continue;
            const int32_t idx = static_cast<int32_t>(h * d.W + w);
            if (arg < 0) arg = idx;
            take(x[pl * d.H * d.W + idx], idx, best, arg);
          }
        y[(pl * Ho + oh) * Wo + ow] = best;
        argmax[(pl * Ho + oh) * Wo + ow] = arg;
      }
}

// Gather form: each input pixel sums, in output order, the gradients of the outputs whose
// window holds it and whose argmax it is.
void max_pool2d_backward_reference(float* dx, const float* dy, const int32_t* argmax, const PoolDims& d) {
  const int64_t Ho = d.out_h(), Wo = d.out_w();
  for (int64_t pl = 0; pl < d.N * d.C; ++pl)
    for (int64_t h = 0; h < d.H; ++h)
      for (int64_t w = 0; w < d.W; ++w) {
        float s = dx[(pl * d.H + h) * d.W + w];
        for (int64_t oh = 0; oh < Ho; ++oh)
          for (int64_t ow = 0; ow < Wo; ++ow) {
            const int64_t o = (pl * Ho + oh) * Wo + ow;
            if (argmax[o] == h * d.W + w) s += dy[o];
          }
        dx[(pl * d.H + h) * d.W + w] = s;
      }
}

}  // namespace comac::kernels
