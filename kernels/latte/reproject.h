// Latte's window re-projection: a past frame's LiDAR points moved into the current frame's
// coordinates by the relative ego pose (current^-1 * past), and its range filter (Latte keeps
// the points within `range` metres of the current sensor).
#pragma once
#include <cstdint>

namespace comac::kernels {

// points: n rows of `stride` floats, x y z first. T: a row-major 3 x 4 rigid transform (double,
// as the poses are). out [n, 3] = T * [x y z 1] (computed in double, stored as float);
// keep[i] = 1 when |out_i| <= range, else 0.
void reproject_points(float* out, uint8_t* keep, const float* points, int64_t n, int64_t stride, const double* T,
                      float range);
// The same, one point at a time through the homogeneous 4 x 4 product (the test's reference).
void reproject_points_reference(float* out, uint8_t* keep, const float* points, int64_t n, int64_t stride,
                                const double* T, float range);

}  // namespace comac::kernels
