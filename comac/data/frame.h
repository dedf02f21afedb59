// Frame: one multi-modal sample, the unit every later piece (models, methods, scoring) consumes.
// The simulator and the real-format loaders fill the same struct, so both paths run the same code.
#pragma once
#include <cstdint>
#include <string>

#include "comac/data/geometry/matrix.h"
#include "tensor/tensor.h"

namespace comac::data {

inline constexpr int32_t kIgnore = -100;  // label of unlabelled / ignored points and pixels

struct Frame {
  Tensor image;          // [3, H, W] float RGB in [0, 1] (network input: RGB/255); undefined if no camera
  Tensor points;         // [N, 4] x, y, z, intensity in the LiDAR frame (metres), only points in the camera view
  IntTensor pixels;      // [N, 2] (row, col) integer pixel of each point (floor of the projection), 0 <= row < H, 0 <= col < W
  IntTensor labels;      // [N] class index in the benchmark's 11-class set, -100 = ignore (scoring / source training only)
  IntTensor label_image; // [H, W] per-pixel class (-100 ignore), when known
  std::string sequence;  // e.g. "02-Night"
  int64_t index = 0;     // frame index in its sequence

  // Beyond the shared minimum:
  IntTensor raw_labels;  // [N] SemanticKITTI raw semantic id of each point (0 = unlabelled), when known
  Tensor depth;          // [H, W] camera z-depth in metres of each pixel's surface, 0 = sky; simulator only
  int64_t height = 0;    // image size, also when there is no image (real scans without image_2)
  int64_t width = 0;
  // Ego pose: world-from-LiDAR rigid transform (row-major 4 x 4, metres), so a row p of
  // `points` is at pose * [x y z 1] in the sequence's world frame (one world per sequence).
  // The simulator knows it; a SemanticKITTI folder gives it from poses.txt. has_pose false:
  // the source has none (identity then), and a method that needs it says so.
  Mat44 pose = mat44_identity();
  bool has_pose = false;

  int64_t num_points() const { return points.defined() ? points.size(0) : 0; }
};

}  // namespace comac::data
