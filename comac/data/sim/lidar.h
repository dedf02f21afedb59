// The LiDAR sweep: one Embree ray per (beam, azimuth) inside the camera's horizontal field of
// view (points outside it are dropped anyway, as xMUDA keeps only points in view). Each return
// gets range noise, an intensity from the surface reflectivity and the incidence angle with
// noise, and the weather's effects: fog extinction with early backscatter returns, rain drop-out
// and raindrop returns (labelled SemanticKITTI "outlier" 1, i.e. ignored). Points are projected
// with the rig's calibration by the same function the SemanticKITTI reader uses.
#pragma once
#include <cstdint>
#include <vector>

#include "comac/data/geometry/camera_calib.h"
#include "comac/data/sim/conditions.h"
#include "comac/data/sim/scene.h"
#include "comac/data/sim/sensors.h"

namespace comac::data::sim {

struct EgoPose {
  Vec3 sensor;   // LiDAR origin in the world
  float yaw = 0; // heading about z (0 = +x)
};

struct LidarPoint {
  float x, y, z, intensity;  // LiDAR frame
  int32_t raw;               // SemanticKITTI raw id of what was hit (1 = outlier: fog / rain)
  int32_t row, col;          // pixel
  uint32_t part;             // Part hit (UINT32_MAX for fog / rain returns)
};

// Fills `out` with the in-view returns, in (beam, azimuth) order. `scratch` is reused across
// frames. Deterministic: every random draw is a hash of (frame_seed, ray index).
void cast_lidar(std::vector<LidarPoint>& out, std::vector<LidarPoint>& scratch, std::vector<uint8_t>& valid,
                const Scene& scene, const LidarConfig& lidar, const CameraConfig& camera,
                const Mat34& projection, const Condition& cond, const EgoPose& pose, uint64_t frame_seed);

// The number of rays cast per sweep for this rig (for benchmarks).
int64_t lidar_rays(const LidarConfig& lidar, const CameraConfig& camera);

}  // namespace comac::data::sim
