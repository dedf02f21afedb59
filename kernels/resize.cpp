#include "kernels/resize.h"

#include <algorithm>
#include <cmath>

#include "tensor/arena.h"
#include "tensor/error.h"
#include "tensor/threads.h"

namespace comac::kernels {

namespace {
// Below this many elements of work a parallel region costs more than it saves.
constexpr int64_t kParallelMin = 32768;
}  // namespace

namespace {
void check_dims(const ResizeDims& d, const char* op) {
  COMAC_CHECK(d.planes >= 0 && d.in_h >= 1 && d.in_w >= 1 && d.out_h >= 1 && d.out_w >= 1, op, ": ", d.planes,
              " planes of ", d.in_h, "x", d.in_w, " to ", d.out_h, "x", d.out_w, ": sizes must be positive");
}

inline int64_t nearest_src(int64_t dst, int64_t in, int64_t out) { return dst * in / out; }

// One bilinear tap pair along one axis, PyTorch's compute_source_index_and_lambda in float.
struct Tap {
  int32_t i0, i1;
  float l0, l1;
};
inline Tap bilinear_tap(int64_t dst, int64_t in, int64_t out) {
  if (in == out) return {static_cast<int32_t>(dst), static_cast<int32_t>(dst), 1.0f, 0.0f};
  const float scale = static_cast<float>(in) / static_cast<float>(out);
  float real = scale * (static_cast<float>(dst) + 0.5f) - 0.5f;
  if (real < 0.0f) real = 0.0f;
  const int64_t i0 = static_cast<int64_t>(real);
  const int64_t i1 = i0 + (i0 < in - 1 ? 1 : 0);
  const float l1 = std::min(std::max(real - static_cast<float>(i0), 0.0f), 1.0f);
  return {static_cast<int32_t>(i0), static_cast<int32_t>(i1), 1.0f - l1, l1};
}
}  // namespace

int64_t resized_size(int64_t n, double s) {
  const int64_t r = std::llround(static_cast<double>(n) * s);
  COMAC_CHECK(std::isfinite(s) && s > 0 && r >= 1, "resized_size: ", n, " * ", s, " rounds to ", r,
              ", expected at least 1");
  return r;
}

// Column indices once per call (arena); parallel over (plane, output row), each writes its
// own row.
void resize_nearest_forward(float* y, const float* x, const ResizeDims& d) {
  check_dims(d, "resize_nearest");
  Arena& arena = thread_arena();
  Arena::Scope scope(arena);
  int32_t* col = arena.alloc<int32_t>(d.out_w);
  for (int64_t j = 0; j < d.out_w; ++j) col[j] = static_cast<int32_t>(nearest_src(j, d.in_w, d.out_w));
  const int64_t rows = d.planes * d.out_h;
#pragma omp parallel for num_threads(comac::num_threads()) schedule(static) if (rows * d.out_w > kParallelMin)
  for (int64_t t = 0; t < rows; ++t) {
    const int64_t pl = t / d.out_h, oh = t % d.out_h;
    const float* xr = x + (pl * d.in_h + nearest_src(oh, d.in_h, d.out_h)) * d.in_w;
    float* yr = y + t * d.out_w;
    for (int64_t j = 0; j < d.out_w; ++j) yr[j] = xr[col[j]];
  }
}

// Gather form: the outputs reading input row h (column w) are a contiguous range, because the
// source index is non-decreasing in the destination. Each input pixel adds its outputs in
// row-major order, as the scatter reference does, and only its own thread writes it.
void resize_nearest_backward(float* dx, const float* dy, const ResizeDims& d) {
  check_dims(d, "resize_nearest");
  Arena& arena = thread_arena();
  Arena::Scope scope(arena);
  // first[h] = the first output index whose source is >= h, for h = 0..in (ranges [first[h], first[h+1])).
  auto firsts = [](int32_t* f, int64_t in, int64_t out) {
    int64_t o = 0;
    for (int64_t h = 0; h <= in; ++h) {
      while (o < out && nearest_src(o, in, out) < h) ++o;
      f[h] = static_cast<int32_t>(o);
    }
  };
  int32_t* fr = arena.alloc<int32_t>(d.in_h + 1);
  int32_t* fc = arena.alloc<int32_t>(d.in_w + 1);
  firsts(fr, d.in_h, d.out_h);
  firsts(fc, d.in_w, d.out_w);
  const int64_t rows = d.planes * d.in_h;
#pragma omp parallel for num_threads(comac::num_threads()) schedule(static) if (rows * d.in_w + d.planes * d.out_h * d.out_w > kParallelMin)
  for (int64_t t = 0; t < rows; ++t) {
    const int64_t pl = t / d.in_h, h = t % d.in_h;
    float* g = dx + t * d.in_w;
    for (int64_t w = 0; w < d.in_w; ++w) {
      float s = g[w];
      for (int64_t oh = fr[h]; oh < fr[h + 1]; ++oh) {
        const float* gr = dy + (pl * d.out_h + oh) * d.out_w;
        for (int64_t ow = fc[w]; ow < fc[w + 1]; ++ow) s += gr[ow];
      }
      g[w] = s;
    }
  }
}

void resize_bilinear_forward(float* y, const float* x, const ResizeDims& d) {
  check_dims(d, "resize_bilinear");
  Arena& arena = thread_arena();
  Arena::Scope scope(arena);
  Tap* col = arena.alloc<Tap>(d.out_w);
  for (int64_t j = 0; j < d.out_w; ++j) col[j] = bilinear_tap(j, d.in_w, d.out_w);
  const int64_t rows = d.planes * d.out_h;
#pragma omp parallel for num_threads(comac::num_threads()) schedule(static) if (rows * d.out_w > kParallelMin)
  for (int64_t t = 0; t < rows; ++t) {
    const int64_t pl = t / d.out_h, oh = t % d.out_h;
    const Tap r = bilinear_tap(oh, d.in_h, d.out_h);
    const float* x0 = x + (pl * d.in_h + r.i0) * d.in_w;
    const float* x1 = x + (pl * d.in_h + r.i1) * d.in_w;
    float* yr = y + t * d.out_w;
    for (int64_t j = 0; j < d.out_w; ++j) {
      const Tap c = col[j];
      yr[j] = r.l0 * (c.l0 * x0[c.i0] + c.l1 * x0[c.i1]) + r.l1 * (c.l0 * x1[c.i0] + c.l1 * x1[c.i1]);
    }
  }
}

// Parallel over planes (neighbouring output rows share input rows); inside a plane the
// outputs scatter in row-major order, so the sums do not depend on the thread count.
void resize_bilinear_backward(float* dx, const float* dy, const ResizeDims& d) {
  check_dims(d, "resize_bilinear");
  Arena& arena = thread_arena();
  Arena::Scope scope(arena);
  Tap* col = arena.alloc<Tap>(d.out_w);
  Tap* row = arena.alloc<Tap>(d.out_h);
  for (int64_t j = 0; j < d.out_w; ++j) col[j] = bilinear_tap(j, d.in_w, d.out_w);
  for (int64_t i = 0; i < d.out_h; ++i) row[i] = bilinear_tap(i, d.in_h, d.out_h);
#pragma omp parallel for num_threads(comac::num_threads()) schedule(static) if (d.planes * d.out_h * d.out_w > kParallelMin)
  for (int64_t pl = 0; pl < d.planes; ++pl) {
    for (int64_t oh = 0; oh < d.out_h; ++oh) {
      const Tap r = row[oh];
      float* g0 = dx + (pl * d.in_h + r.i0) * d.in_w;
      float* g1 = dx + (pl * d.in_h + r.i1) * d.in_w;
      const float* gy = dy + (pl * d.out_h + oh) * d.out_w;
      for (int64_t j = 0; j < d.out_w; ++j) {
        const Tap c = col[j];
        const float g = gy[j];
        g0[c.i0] += r.l0 * c.l0 * g;
        g0[c.i1] += r.l0 * c.l1 * g;
        g1[c.i0] += r.l1 * c.l0 * g;
        g1[c.i1] += r.l1 * c.l1 * g;
      }
    }
  }
}

void resize_nearest_forward_reference(float* y, const float* x, const ResizeDims& d) {
  check_dims(d, "resize_nearest");
  for (int64_t pl = 0; pl < d.planes; ++pl)
    for (int64_t i = 0; i < d.out_h; ++i)
      for (int64_t j = 0; j < d.out_w; ++j) {
        // floor(dst * in / out) in double: exact for these sizes.
        const int64_t h = static_cast<int64_t>(std::floor(static_cast<double>(i) * d.in_h / d.out_h));
        const int64_t w = static_cast<int64_t>(std::floor(static_cast<double>(j) * d.in_w / d.out_w));
        y[(pl * d.out_h + i) * d.out_w + j] = x[(pl * d.in_h + h) * d.in_w + w];
      }
}

void resize_nearest_backward_reference(float* dx, const float* dy, const ResizeDims& d) {
  check_dims(d, "resize_nearest");
  for (int64_t pl = 0; pl < d.planes; ++pl)
    for (int64_t i = 0; i < d.out_h; ++i)
      for (int64_t j = 0; j < d.out_w; ++j) {
        const int64_t h = static_cast<int64_t>(std::floor(static_cast<double>(i) * d.in_h / d.out_h));
        const int64_t w = static_cast<int64_t>(std::floor(static_cast<double>(j) * d.in_w / d.out_w));
        dx[(pl * d.in_h + h) * d.in_w + w] += dy[(pl * d.out_h + i) * d.out_w + j];
      }
}

void resize_bilinear_forward_reference(float* y, const float* x, const ResizeDims& d) {
  check_dims(d, "resize_bilinear");
  for (int64_t pl = 0; pl < d.planes; ++pl)
    for (int64_t i = 0; i < d.out_h; ++i)
      for (int64_t j = 0; j < d.out_w; ++j) {
        const Tap r = bilinear_tap(i, d.in_h, d.out_h), c = bilinear_tap(j, d.in_w, d.out_w);
        auto X = [&](int64_t h, int64_t w) { return x[(pl * d.in_h + h) * d.in_w + w]; };
        y[(pl * d.out_h + i) * d.out_w + j] =
            r.l0 * (c.l0 * X(r.i0, c.i0) + c.l1 * X(r.i0, c.i1)) + r.l1 * (c.l0 * X(r.i1, c.i0) + c.l1 * X(r.i1, c.i1));
      }
}

void resize_bilinear_backward_reference(float* dx, const float* dy, const ResizeDims& d) {
  check_dims(d, "resize_bilinear");
  for (int64_t pl = 0; pl < d.planes; ++pl)
    for (int64_t i = 0; i < d.out_h; ++i)
      for (int64_t j = 0; j < d.out_w; ++j) {
        const Tap r = bilinear_tap(i, d.in_h, d.out_h), c = bilinear_tap(j, d.in_w, d.out_w);
        const float g = dy[(pl * d.out_h + i) * d.out_w + j];
        auto G = [&](int64_t h, int64_t w) -> float& { return dx[(pl * d.in_h + h) * d.in_w + w]; };
        G(r.i0, c.i0) += r.l0 * c.l0 * g;
        G(r.i0, c.i1) += r.l0 * c.l1 * g;
        G(r.i1, c.i0) += r.l1 * c.l0 * g;
        G(r.i1, c.i1) += r.l1 * c.l1 * g;
      }
}

}  // namespace comac::kernels
