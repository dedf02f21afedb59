// Projection of LiDAR points into the camera image, as xMUDA's SemanticKITTI preprocessing does:
// keep x > 0, project with P (3 x 4), divide by the third coordinate, keep 0 < u < W and
// 0 < v < H strictly, pixel (row, col) = (floor v, floor u). The simulator uses this same function,
// so simulated and real frames agree on which points are in view and at which pixel.
#pragma once
#include <cstdint>
#include <vector>

#include "comac/data/geometry/matrix.h"
#include "tensor/tensor.h"

namespace comac::data {

struct ProjectedPoint {
  int64_t index;  // row of the input point
  int32_t row, col;
};

// points [N, >= 3] (x, y, z first). Appends the points in view, in input order, to `out`
// (cleared first). A non-finite coordinate is a comac::Error naming `what` and the point.
void project_points(std::vector<ProjectedPoint>& out, const float* points, int64_t n, int64_t stride,
                    const Mat34& P, int64_t height, int64_t width, const char* what);

// One point: returns false when out of view.
inline bool project_point(int32_t* row, int32_t* col, double x, double y, double z, const Mat34& P,
                          int64_t height, int64_t width);

}  // namespace comac::data

#include <cmath>

namespace comac::data {
inline bool project_point(int32_t* row, int32_t* col, double x, double y, double z, const Mat34& P,
                          int64_t height, int64_t width) {
  if (!(x > 0.0)) return false;
  const double w = P[8] * x + P[9] * y + P[10] * z + P[11];
  if (!(w > 0.0)) return false;  // behind the camera (x > 0 but beside a very wide lens)
  const double u = (P[0] * x + P[1] * y + P[2] * z + P[3]) / w;
  const double v = (P[4] * x + P[5] * y + P[6] * z + P[7]) / w;
  if (!(u > 0.0 && u < static_cast<double>(width) && v > 0.0 && v < static_cast<double>(height)))
    return false;
  *row = static_cast<int32_t>(std::floor(v));
  *col = static_cast<int32_t>(std::floor(u));
  return true;
}
}  // namespace comac::data
