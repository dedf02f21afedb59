#include "comac/capi/sensor_frame.h"

#include <cmath>

#include "comac/data/geometry/camera_calib.h"
#include "comac/data/geometry/projection.h"
#include "tensor/error.h"

namespace comac::capi {

namespace {
data::Mat34 matrix34(const float* m, const char* what) {
  data::Mat34 out{};
  for (int i = 0; i < 12; ++i) {
    COMAC_CHECK(std::isfinite(m[i]), what, ": entry ", i / 4, ",", i % 4, " is not finite (", m[i], ")");
    out[i] = m[i];
  }
  return out;
}
}  // namespace

SensorFrame sensor_frame(const float* points, int64_t n, int stride, const float* image_hwc, int h, int w,
                         const float* P, const float* Tr) {
  data::Calib calib;
  calib.P2 = matrix34(P, "P");
  calib.velo_to_cam = data::mat44_from_34(matrix34(Tr, "Tr"));
  for (int64_t i = 0; i < n; ++i)
    COMAC_CHECK(std::isfinite(points[i * stride + 3]), "points: point ", i, " has a non-finite intensity (",
                points[i * stride + 3], ")");
  std::vector<data::ProjectedPoint> seen;
  data::project_points(seen, points, n, stride, calib.projection(), h, w, "points");

  SensorFrame s;
  s.input_points = n;
  data::Frame& f = s.frame;
  f.height = h;
  f.width = w;
  f.sequence = "capi";
  const int64_t m = static_cast<int64_t>(seen.size());
  f.points = Tensor::empty({m, 4});
  f.pixels = IntTensor::empty({m, 2});
  f.labels = IntTensor::full({m}, data::kIgnore);  // unknown: the embedder has no ground truth
  s.in_view.resize(seen.size());
  for (int64_t j = 0; j < m; ++j) {
    const float* p = points + seen[j].index * stride;
    for (int k = 0; k < 4; ++k) f.points[4 * j + k] = p[k];
    f.pixels[2 * j] = seen[j].row;
    f.pixels[2 * j + 1] = seen[j].col;
    s.in_view[j] = seen[j].index;
  }
  if (image_hwc) {
    // The networks take [3, H, W]; the embedder's images are interleaved.
    f.image = Tensor::empty({3, h, w});
    const int64_t plane = int64_t{h} * w;
    for (int64_t px = 0; px < plane; ++px)
      for (int64_t c = 0; c < 3; ++c) {
        const float v = image_hwc[3 * px + c];
        COMAC_CHECK(v >= 0.0f && v <= 1.0f, "image_rgb: pixel (", px / w, ", ", px % w, ") channel ", c, " is ", v,
                    ", expected a value in [0, 1]");
        f.image[c * plane + px] = v;
      }
  }
  return s;
}

}  // namespace comac::capi
