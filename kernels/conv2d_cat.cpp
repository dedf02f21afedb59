#include "kernels/conv2d_cat.h"

#include <algorithm>
#include <cstring>

#include "kernels/winograd.h"
#include "tensor/arena.h"
#include "tensor/error.h"

namespace comac::kernels {

namespace {
void check_cat(const Conv2dShape& s, int64_t ca, const ConvInputPreop& pre, const char* where) {
  conv2d_check(s);
  COMAC_CHECK(ca >= 0 && ca < s.Ci, where, ": the first input's ", ca, " channels must split the ", s.Ci,
              " input channels of ", s.str());
  COMAC_CHECK(!pre.scale || (pre.shift && pre.first >= 0 && pre.first < s.Ci), where, ": input pre-op from channel ",
              pre.first, " of ", s.Ci, " (scale and shift both given)");
}
// [xa; xb] per image into scratch [N, Ci, H, W], the pre-op applied.
void stack(float* x, const float* xa, const float* xb, int64_t ca, const Conv2dShape& s, const ConvInputPreop& pre) {
  const int64_t HW = s.H * s.W, cb = s.Ci - ca;
  for (int64_t n = 0; n < s.N; ++n)
    for (int64_t c = 0; c < s.Ci; ++c) {
      const float* src = c < ca ? xa + (n * ca + c) * HW : xb + (n * cb + c - ca) * HW;
      float* dst = x + (n * s.Ci + c) * HW;
      if (pre.scale && c >= pre.first) {
        const float sc = pre.scale[c - pre.first], sh = pre.shift[c - pre.first];
        for (int64_t i = 0; i < HW; ++i) dst[i] = std::max(src[i] * sc + sh, 0.0f);
      } else {
        std::memcpy(dst, src, sizeof(float) * static_cast<size_t>(HW));
      }
    }
}
}  // namespace

void conv2d_forward_cat(float* y, const float* xa, const float* xb, int64_t ca, const float* w, const float* b,
                        const Conv2dShape& s, const ConvInputPreop& pre) {
  check_cat(s, ca, pre, "conv2d_forward_cat");
  if (conv2d_uses_winograd(s)) return winograd_conv3x3_forward_cat(y, xa, xb, ca, w, b, s, 4, pre);
  Arena& arena = thread_arena();
  Arena::Scope scope(arena);
  float* x = arena.alloc<float>(static_cast<size_t>(s.x_numel()));
  stack(x, xa, xb, ca, s, pre);
  conv2d_forward(y, x, w, b, s);
}

void conv2d_backward_input_cat(float* dxa, float* dxb, int64_t ca, const float* dy, const float* w,
                               const Conv2dShape& s) {
  check_cat(s, ca, {}, "conv2d_backward_input_cat");
  if (conv2d_uses_winograd(s)) return winograd_conv3x3_backward_input_cat(dxa, dxb, ca, dy, w, s, 4);
  Arena& arena = thread_arena();
  Arena::Scope scope(arena);
  float* dx = arena.alloc<float>(static_cast<size_t>(s.x_numel()));
  std::memset(dx, 0, sizeof(float) * static_cast<size_t>(s.x_numel()));
  conv2d_backward_input(dx, dy, w, s);
  const int64_t HW = s.H * s.W, cb = s.Ci - ca;
  for (int64_t n = 0; n < s.N; ++n) {
    const float* src = dx + n * s.Ci * HW;
    if (dxa)
      for (int64_t i = 0; i < ca * HW; ++i) dxa[n * ca * HW + i] += src[i];
    if (dxb)
      for (int64_t i = 0; i < cb * HW; ++i) dxb[n * cb * HW + i] += src[ca * HW + i];
  }
}

void conv2d_backward_weight_cat(float* dw, float* db, const float* dy, const float* xa, const float* xb, int64_t ca,
                                const Conv2dShape& s, const ConvInputPreop& pre) {
  check_cat(s, ca, pre, "conv2d_backward_weight_cat");
  if (conv2d_uses_winograd(s)) return winograd_conv3x3_backward_weight_cat(dw, db, dy, xa, xb, ca, s, 4, pre);
  Arena& arena = thread_arena();
  Arena::Scope scope(arena);
  float* x = arena.alloc<float>(static_cast<size_t>(s.x_numel()));
  stack(x, xa, xb, ca, s, pre);
  conv2d_backward_weight(dw, db, dy, x, s);
}

}  // namespace comac::kernels
