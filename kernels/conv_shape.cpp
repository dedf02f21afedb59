#include "kernels/conv_shape.h"

#include "tensor/error.h"

namespace comac::kernels {

std::string Conv2dShape::str() const {
  return comac::str("x[", N, ",", Ci, ",", H, ",", W, "] w[", Co, ",", Ci, ",", Kh, ",", Kw, "] stride ", stride_h,
                    "x", stride_w, " pad ", pad_h, "x", pad_w);
}

void conv2d_check(const Conv2dShape& s) {
  COMAC_CHECK(s.N >= 1 && s.Ci >= 1 && s.H >= 1 && s.W >= 1 && s.Co >= 1 && s.Kh >= 1 && s.Kw >= 1,
              "conv2d: sizes must be positive: ", s.str());
  COMAC_CHECK(s.stride_h >= 1 && s.stride_w >= 1, "conv2d: stride must be positive: ", s.str());
  COMAC_CHECK(s.pad_h >= 0 && s.pad_w >= 0, "conv2d: padding must be non-negative: ", s.str());
  COMAC_CHECK(s.H + 2 * s.pad_h >= s.Kh && s.W + 2 * s.pad_w >= s.Kw,
              "conv2d: kernel larger than the padded input: ", s.str());
}

void conv_parts_check(const Conv2dShape& s, int64_t ca, const ConvInputPreop& pre, const char* where) {
  COMAC_CHECK(ca >= 0 && ca < s.Ci, where, ": the first input's ", ca, " channels must split the ", s.Ci,
              " input channels of ", s.str());
  COMAC_CHECK(!pre.scale || (pre.shift && pre.first >= 0 && pre.first < s.Ci), where, ": input pre-op from channel ",
              pre.first, " of ", s.Ci, " (scale and shift both given)");
}

std::string ConvTranspose2dShape::str() const {
  return comac::str("x[", N, ",", Ci, ",", H, ",", W, "] w[", Ci, ",", Co, ",2,2]");
}

void conv_transpose2d_check(const ConvTranspose2dShape& s) {
  COMAC_CHECK(s.N >= 1 && s.Ci >= 1 && s.H >= 1 && s.W >= 1 && s.Co >= 1,
              "conv_transpose2d: sizes must be positive: ", s.str());
}

}  // namespace comac::kernels
