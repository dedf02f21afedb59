// The small fixed-size matrices of camera geometry: 3 x 4 projections and 4 x 4 rigid
// transforms, row-major doubles as KITTI's calibration files write them.
#pragma once
#include <array>

namespace comac::data {

using Mat34 = std::array<double, 12>;  // row-major 3 x 4
using Mat44 = std::array<double, 16>;  // row-major 4 x 4

constexpr Mat44 mat44_identity() { return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}; }
Mat44 mat44_from_34(const Mat34& m);  // appends the row 0 0 0 1
Mat44 mat44_from_33(const std::array<double, 9>& r);
Mat44 mul44(const Mat44& a, const Mat44& b);
Mat34 mul34_44(const Mat34& a, const Mat44& b);
// Inverse of an affine 4 x 4 (last row 0 0 0 1): [A t]^-1 = [A^-1, -A^-1 t]. A singular or
// non-finite A, or another last row, is a comac::Error naming `what`.
Mat44 affine_inverse(const Mat44& m, const char* what);

}  // namespace comac::data
