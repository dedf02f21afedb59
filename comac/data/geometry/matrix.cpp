#include "comac/data/geometry/matrix.h"

namespace comac::data {

Mat44 mat44_identity() {
  Mat44 m{};
  m[0] = m[5] = m[10] = m[15] = 1.0;
  return m;
}

Mat44 mat44_from_34(const Mat34& a) {
  Mat44 m{};
  for (int i = 0; i < 12; ++i) m[i] = a[i];
  m[15] = 1.0;
  return m;
}

Mat44 mat44_from_33(const std::array<double, 9>& r) {
  Mat44 m = mat44_identity();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m[4 * i + j] = r[3 * i + j];
  return m;
}

Mat44 mul44(const Mat44& a, const Mat44& b) {
  Mat44 c{};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      double s = 0.0;
      for (int k = 0; k < 4; ++k) s += a[4 * i + k] * b[4 * k + j];
      c[4 * i + j] = s;
    }
  return c;
}

Mat34 mul34_44(const Mat34& a, const Mat44& b) {
  Mat34 c{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 4; ++j) {
      double s = 0.0;
      for (int k = 0; k < 4; ++k) s += a[4 * i + k] * b[4 * k + j];
      c[4 * i + j] = s;
    }
  return c;
}

}  // namespace comac::data
