#include "comac/data/geometry/projection.h"

#include "tensor/error.h"

namespace comac::data {

void project_points(std::vector<ProjectedPoint>& out, const float* points, int64_t n, int64_t stride,
                    const Mat34& P, int64_t height, int64_t width, const char* what) {
  out.clear();
  for (int64_t i = 0; i < n; ++i) {
    const float* p = points + i * stride;
    COMAC_CHECK(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]), what, ": point ", i,
                " has a non-finite coordinate (", p[0], ", ", p[1], ", ", p[2], ")");
    int32_t row, col;
    if (project_point(&row, &col, p[0], p[1], p[2], P, height, width)) out.push_back({i, row, col});
  }
}

}  // namespace comac::data
