// The small fixed-size matrices of camera geometry: 3 x 4 projections and 4 x 4 rigid
// transforms, row-major doubles as KITTI's calibration files write them.
#pragma once
#include <array>

namespace comac::data {

using Mat34 = std::array<double, 12>;  // row-major 3 x 4
using Mat44 = std::array<double, 16>;  // row-major 4 x 4

Mat44 mat44_identity();
Mat44 mat44_from_34(const Mat34& m);  // appends the row 0 0 0 1
Mat44 mat44_from_33(const std::array<double, 9>& r);
Mat44 mul44(const Mat44& a, const Mat44& b);
Mat34 mul34_44(const Mat34& a, const Mat44& b);

}  // namespace comac::data
