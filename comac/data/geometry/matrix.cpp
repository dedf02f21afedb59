#include "comac/data/geometry/matrix.h"

#include <cmath>

#include "tensor/error.h"

namespace comac::data {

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

Mat44 affine_inverse(const Mat44& m, const char* what) {
  COMAC_CHECK(m[12] == 0 && m[13] == 0 && m[14] == 0 && m[15] == 1, what, ": last row is not 0 0 0 1");
  auto a = [&m](int i, int j) { return m[4 * i + j]; };
  // Cofactors of the 3 x 3 block, transposed: the adjugate.
  double inv[9] = {a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1), a(0, 2) * a(2, 1) - a(0, 1) * a(2, 2),
                   a(0, 1) * a(1, 2) - a(0, 2) * a(1, 1), a(1, 2) * a(2, 0) - a(1, 0) * a(2, 2),
                   a(0, 0) * a(2, 2) - a(0, 2) * a(2, 0), a(0, 2) * a(1, 0) - a(0, 0) * a(1, 2),
                   a(1, 0) * a(2, 1) - a(1, 1) * a(2, 0), a(0, 1) * a(2, 0) - a(0, 0) * a(2, 1),
                   a(0, 0) * a(1, 1) - a(0, 1) * a(1, 0)};
  const double det = a(0, 0) * inv[0] + a(0, 1) * inv[3] + a(0, 2) * inv[6];
  COMAC_CHECK(std::isfinite(det) && std::fabs(det) > 1e-12, what, ": the 3 x 3 block is singular (det ", det, ")");
  Mat44 r = mat44_identity();
  for (int i = 0; i < 3; ++i) {
    double t = 0.0;
    for (int j = 0; j < 3; ++j) {
      r[4 * i + j] = inv[3 * i + j] / det;
      t -= r[4 * i + j] * a(j, 3);
    }
    r[4 * i + 3] = t;
  }
  return r;
}

}  // namespace comac::data
