// Helpers of the pose tests: how well two clouds overlap once one is moved into the other's
// frame, and the relative transform of two frames' poses.
#pragma once
#include <cmath>
#include <cstdint>
#include <unordered_set>

#include "comac/data/frame.h"
#include "comac/data/geometry/matrix.h"

namespace comac::test {

// Share of b's points above the ground (z > min_z in its LiDAR frame: flat ground looks the same
// from anywhere along the road) that, moved by `b_to_a`, land in a 0.2 m voxel holding one of
// a's points.
inline double pose_overlap(const data::Frame& a, const data::Frame& b, const data::Mat44& b_to_a, double min_z) {
  auto key = [](double x, double y, double z) {
    auto q = [](double v) { return static_cast<int64_t>(std::floor(v / 0.2)) & 0x1fffff; };
    return (q(x) << 42) | (q(y) << 21) | q(z);
  };
  std::unordered_set<int64_t> occupied;
  for (int64_t i = 0; i < a.num_points(); ++i)
    occupied.insert(key(a.points[4 * i], a.points[4 * i + 1], a.points[4 * i + 2]));
  int64_t hit = 0, above = 0;
  for (int64_t i = 0; i < b.num_points(); ++i) {
    const double p[3] = {b.points[4 * i], b.points[4 * i + 1], b.points[4 * i + 2]};
    if (p[2] <= min_z) continue;
    ++above;
    double q[3];
    for (int r = 0; r < 3; ++r) q[r] = b_to_a[4 * r] * p[0] + b_to_a[4 * r + 1] * p[1] + b_to_a[4 * r + 2] * p[2] + b_to_a[4 * r + 3];
    hit += occupied.count(key(q[0], q[1], q[2]));
  }
  return static_cast<double>(hit) / static_cast<double>(above);
}

// The transform from `from`'s LiDAR frame to `to`'s.
inline data::Mat44 relative_pose(const data::Frame& to, const data::Frame& from) {
  return data::mul44(data::affine_inverse(to.pose, "test"), from.pose);
}

}  // namespace comac::test
