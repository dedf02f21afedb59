// The C API's input as a data::Frame: raw LiDAR points, an optional interleaved RGB image and
// KITTI-style calibration, projected with the library's own projection (the KITTI reader's
// rule: only points in the camera's view enter the frame).
#pragma once
#include <cstdint>
#include <vector>

#include "comac/data/frame.h"

namespace comac::capi {

struct SensorFrame {
  data::Frame frame;             // the points in view, in input order, with their pixels
  std::vector<int64_t> in_view;  // input row of each frame point
  int64_t input_points = 0;      // n as pushed
};

// points [n, stride >= 4]; image_hwc [h, w, 3] in [0, 1] or null; P 3 x 4 and Tr 3 x 4
// (LiDAR -> rectified camera), row-major. Bad values are a comac::Error naming them.
SensorFrame sensor_frame(const float* points, int64_t n, int stride, const float* image_hwc, int h, int w,
                         const float* P, const float* Tr);

}  // namespace comac::capi
