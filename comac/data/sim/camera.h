// The camera: one primary Embree ray per pixel centre (pinhole, the rig's intrinsics), shading
// with a shadow ray to the sun, fog, exposure and tone curve, vignetting; then the weather's
// image effects (rain blur and streaks) and sensor noise (scaled by the condition's gain), and
// 8-bit quantisation, so the image equals what a PNG round trip gives back. Also the per-pixel
// label image (raw ids of the primary hit, 0 = sky) and the z-depth.
#pragma once
#include <cstdint>
#include <vector>

#include "comac/data/sim/lidar.h"
#include "comac/data/sim/shading.h"

namespace comac::data::sim {

// image: [3, H, W] values k / 255; raw_labels, depth: [H, W]. `scratch` is reused across frames.
// Deterministic: noise and streaks are hashes of (frame_seed, pixel or streak index).
void render_camera(float* image, int32_t* raw_labels, float* depth, std::vector<float>& scratch,
                   const Scene& scene, const Lighting& lighting, const CameraConfig& camera, const EgoPose& pose,
                   const Condition& cond, uint64_t frame_seed);

}  // namespace comac::data::sim
