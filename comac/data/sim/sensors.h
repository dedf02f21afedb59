// Sensor models and their presets: the LiDAR (beam elevations, azimuth sampling, mounting
// height, range) and the pinhole camera (intrinsics, size, position relative to the LiDAR).
// The rig's KITTI-style calibration (P2, Tr) is what the simulator's projection and the
// SemanticKITTI writer both use.
//
//   LiDAR preset  beams  elevations                 azimuth                height  used by
//   hdl64         64     +2.0..-8.33 (32, 1/3 deg), 0.18 deg grid          1.73 m  sim-kitti (source;
//                        -8.83..-24.9 (32, 1/2 deg)                                HDL-64E-like, KITTI)
//   synthia64     64     evenly over [-15, +15]     random, 0.32 deg mean  1.60 m  s2s (the paper's
//                                                                                  depth-image LiDAR)
//   waymo64       64     evenly over [-17.6, +2.4]  0.16 deg grid          2.10 m  s2w (Waymo TOP-like)
//   hdl32         32     evenly over [-30.67, +10.67] 0.2 deg grid         1.80 m  a 32-beam variant
//
//   camera preset  focal (at width 480)   principal point      offset from the LiDAR
//   kitti          721.54 px (37 deg)     (W/2, 0.327 H)       0.27 m ahead, 0.08 m below: KITTI's
//                                                               P2 / Tr geometry and xMUDA's 480 x 302
//                                                               bottom crop of the 1241 x 376 image
//   kitti-full     721.54 * W / 1241      (0.49 W, 0.46 H)     as kitti; render 1241 x 376 and crop
//   wide           514.7 px (50 deg)      (W/2, H/2)           co-located (synthia: points come from
//                                                               the camera's own depth image)
//   waymo          514.7 px (50 deg)      (W/2, 0.45 H)        0.1 m ahead, 0.25 m below
// The focal length scales with the width, so any size keeps the preset's field of view.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "comac/data/geometry/camera_calib.h"
#include "comac/data/sim/vec.h"

namespace comac::data::sim {

struct LidarConfig {
  std::string name = "hdl64";
  std::vector<float> elevations_deg;  // one per beam, top to bottom
  float azimuth_step_deg = 0.18f;     // grid step, or mean spacing when random
  bool random_azimuth = false;        // sample azimuths uniformly per beam and frame (depth-image LiDAR)
  float height = 1.73f;               // mounting height above the road (m)
  float min_range = 1.0f, max_range = 100.0f;
};

struct CameraConfig {
  std::string name = "kitti";
  int64_t width = 240, height = 151;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  Vec3 offset{0.27f, 0.0f, -0.08f};  // camera origin in the LiDAR frame (x forward, y left, z up)
};

LidarConfig lidar_preset(const std::string& name);
// Evenly spaced beams from top to bottom (degrees), replacing the preset's pattern.
void set_even_beams(LidarConfig& lidar, int beams, float top_deg, float bottom_deg);
CameraConfig camera_preset(const std::string& name, int64_t width, int64_t height);
std::vector<std::string> lidar_preset_names();
std::vector<std::string> camera_preset_names();

// KITTI-style calibration of the rig: P2 = K [I | 0], Tr = LiDAR -> camera (axes x right,
// y down, z forward).
Calib rig_calib(const CameraConfig& camera);
// Horizontal half field of view of the camera (radians), for the LiDAR's azimuth window.
float camera_half_hfov(const CameraConfig& camera);

}  // namespace comac::data::sim
