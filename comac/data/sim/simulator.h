// SequenceSimulator: one simulated sequence. Builds its street scene (one Embree BVH shared by
// LiDAR and camera) from the sequence's seed and style, then renders frame after frame as the
// ego vehicle drives along its lane: the LiDAR points in view with their pixels and labels, the
// image, the label image and the depth. Everything is a function of (seed, frame index), so
// any frame can be rendered on its own and twice gives the same bytes.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "comac/data/classes.h"
#include "comac/data/frame.h"
#include "comac/data/geometry/camera_calib.h"
#include "comac/data/sim/camera.h"
#include "comac/data/sim/street.h"
#include "comac/data/simulator_hook.h"
#include "comac/data/stream_config.h"

namespace comac::data::sim {

// The frame's ego pose (data::Frame::pose): LiDAR point q is at sensor + Rz(yaw) q in the world.
Mat44 world_from_lidar(const EgoPose& p);

class SequenceSimulator final : public SimulatedSequence {
 public:
  // width x height: the camera image size (intrinsics scale with it).
  SequenceSimulator(const SequenceSpec& spec, int64_t width, int64_t height, const ClassSet& classes);

  int64_t num_frames() const { return spec_.frames; }
  // Renders frame `index` (0-based within this sequence) into `out`, reusing its tensors when
  // their shapes fit and nobody else holds them.
  void render(int64_t index, Frame& out) override;

  EgoPose pose(int64_t index) const;
  const Calib& calib() const override { return calib_; }
  const Scene& scene() const { return scene_; }
  const Street& street() const { return street_; }
  const Condition& condition() const { return cond_; }
  const LidarConfig& lidar() const { return lidar_; }
  const CameraConfig& camera() const { return camera_; }
  const SequenceSpec& spec() const { return spec_; }
  // The LiDAR returns of the last render (with the Part each one hit), for tests.
  const std::vector<LidarPoint>& last_returns() const { return returns_; }

 private:
  SequenceSpec spec_;
  const ClassSet* classes_;
  Condition cond_;
  SceneStyle style_;
  LidarConfig lidar_;
  CameraConfig camera_;
  Calib calib_;
  Mat34 projection_{};
  Scene scene_;
  Street street_;
  int64_t first_frame_ = 0;  // trajectory offset (part k of n)
  Lighting lighting_;
  std::vector<LidarPoint> returns_, lidar_slots_;
  std::vector<uint8_t> lidar_valid_;
  std::vector<float> camera_scratch_;
  std::vector<int32_t> raw_label_image_;
};

}  // namespace comac::data::sim
