#include "kernels/im2col.h"

#include <algorithm>
#include <cstring>

namespace comac::kernels {

namespace {
// Smallest ow >= 0 with ow * stride >= v.
int64_t first_at_least(int64_t v, int64_t stride) { return v <= 0 ? 0 : (v + stride - 1) / stride; }

// The output columns [lo, hi) whose input column ow*sw - pw + kw lies inside [0, W).
struct ColRange {
  int64_t lo, hi;
};
ColRange valid_columns(const Conv2dShape& s, int64_t kw, int64_t Wo) {
  const int64_t lo = std::min(Wo, first_at_least(s.pad_w - kw, s.stride_w));
  const int64_t hi = std::max(lo, std::min(Wo, first_at_least(s.W + s.pad_w - kw, s.stride_w)));
  return {lo, hi};
}
}  // namespace

void im2col_band(float* col, const float* x_n, const Conv2dShape& s, int64_t oh0, int64_t oh1, int64_t ci0,
                 int64_t nci) {
  const int64_t Wo = s.Wo(), P = (oh1 - oh0) * Wo, HW = s.H * s.W, sw = s.stride_w;
  for (int64_t c = 0; c < nci; ++c) {
    const float* xc = x_n + (ci0 + c) * HW;
    for (int64_t kh = 0; kh < s.Kh; ++kh) {
      for (int64_t kw = 0; kw < s.Kw; ++kw) {
        float* dst = col + ((c * s.Kh + kh) * s.Kw + kw) * P;
        const ColRange r = valid_columns(s, kw, Wo);
        for (int64_t oh = oh0; oh < oh1; ++oh, dst += Wo) {
          const int64_t ih = oh * s.stride_h - s.pad_h + kh;
          if (ih < 0 || ih >= s.H) {
            std::memset(dst, 0, sizeof(float) * Wo);
            continue;
          }
          // Output column ow reads input column ow*sw + off, inside the row for ow in [r.lo, r.hi).
          const float* row = xc + ih * s.W;
          const int64_t off = kw - s.pad_w;
          std::fill(dst, dst + r.lo, 0.0f);
          if (sw == 1) {
            if (r.hi > r.lo) std::memcpy(dst + r.lo, row + r.lo + off, sizeof(float) * (r.hi - r.lo));
          } else {
            for (int64_t ow = r.lo; ow < r.hi; ++ow) dst[ow] = row[ow * sw + off];
          }
          std::fill(dst + r.hi, dst + Wo, 0.0f);
        }
      }
    }
  }
}

void col2im_band(float* dx_n, const float* col, const Conv2dShape& s, int64_t oh0, int64_t oh1, int64_t ci0,
                 int64_t nci) {
  const int64_t Wo = s.Wo(), P = (oh1 - oh0) * Wo, HW = s.H * s.W, sw = s.stride_w;
  for (int64_t c = 0; c < nci; ++c) {
    float* dxc = dx_n + (ci0 + c) * HW;
    for (int64_t kh = 0; kh < s.Kh; ++kh) {
      for (int64_t kw = 0; kw < s.Kw; ++kw) {
        const float* src = col + ((c * s.Kh + kh) * s.Kw + kw) * P;
        const ColRange r = valid_columns(s, kw, Wo);
        for (int64_t oh = oh0; oh < oh1; ++oh, src += Wo) {
          const int64_t ih = oh * s.stride_h - s.pad_h + kh;
          if (ih < 0 || ih >= s.H) continue;
          float* row = dxc + ih * s.W;
          const int64_t off = kw - s.pad_w;
          if (sw == 1) {
            for (int64_t ow = r.lo; ow < r.hi; ++ow) row[ow + off] += src[ow];
          } else {
            for (int64_t ow = r.lo; ow < r.hi; ++ow) row[ow * sw + off] += src[ow];
          }
        }
      }
    }
  }
}

}  // namespace comac::kernels
