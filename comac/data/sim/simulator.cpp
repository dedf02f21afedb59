#include "comac/data/sim/simulator.h"

#include <algorithm>
#include <cmath>

#include "comac/data/sim/hash_noise.h"
#include "tensor/error.h"

namespace comac::data::sim {

namespace {
constexpr float kStartX = 15.0f;     // where frame 0 of the trajectory is
constexpr float kMinLength = 170.0f; // streets are at least this long, so short runs share the scene
constexpr float kWobble = 0.25f;     // lateral drift of the ego in its lane (m)
constexpr float kWobblePeriod = 47.0f;

template <class T>
void ensure(BasicTensor<T>& t, const Shape& s) {
  if (!t.defined() || t.shape() != s || t.use_count() > 1) t = BasicTensor<T>::empty(s);
}
}  // namespace

SequenceSimulator::SequenceSimulator(const SequenceSpec& spec, int64_t width, int64_t height,
                                     const ClassSet& classes)
    : spec_(spec), classes_(&classes) {
  COMAC_CHECK(spec.path.empty(), "sequence ", spec.name, ": has a path (", spec.path, "), not a simulated sequence");
  COMAC_CHECK(spec.frames >= 1, "sequence ", spec.name, ": frames = ", spec.frames);
  cond_ = make_condition(spec.conditions);
  style_ = scene_style(spec.style);
  lidar_ = lidar_preset(spec.lidar);
  if (spec.lidar_beams > 0 || !std::isnan(spec.lidar_top) || !std::isnan(spec.lidar_bottom))
    set_even_beams(lidar_, spec.lidar_beams > 0 ? spec.lidar_beams : static_cast<int>(lidar_.elevations_deg.size()),
                   std::isnan(spec.lidar_top) ? lidar_.elevations_deg.front() : spec.lidar_top,
                   std::isnan(spec.lidar_bottom) ? lidar_.elevations_deg.back() : spec.lidar_bottom);
  if (spec.lidar_step > 0) lidar_.azimuth_step_deg = spec.lidar_step;
  if (spec.lidar_height > 0) lidar_.height = spec.lidar_height;
  if (spec.lidar_range > 0) lidar_.max_range = spec.lidar_range;
  camera_ = camera_preset(spec.camera, width, height);
  calib_ = rig_calib(camera_);
  projection_ = calib_.projection();
  first_frame_ = static_cast<int64_t>(spec.part - 1) * spec.frames;
  const int64_t total = static_cast<int64_t>(spec.parts) * spec.frames;
  const float driven = kStartX + static_cast<float>(total) * spec.step;
  const float length = std::max(kMinLength, std::ceil(driven + 2 + kStreetLookahead));
  street_ = build_street(scene_, style_, cond_.season, spec.seed, length);
  scene_.commit();
}

EgoPose SequenceSimulator::pose(int64_t index) const {
  const float x = kStartX + static_cast<float>(first_frame_ + index) * spec_.step;
  const float w = 2 * kPi / kWobblePeriod;
  const float phase = static_cast<float>(spec_.seed % 97);
  EgoPose p;
  p.sensor = Vec3(x, street_.ego_y + kWobble * std::sin(w * x + phase), lidar_.height);
  p.yaw = std::atan(kWobble * w * std::cos(w * x + phase));
  return p;
}

Mat44 world_from_lidar(const EgoPose& p) {
  // The rays are turned by the float cos / sin of the yaw (lidar.cpp): the same numbers here.
  const double c = std::cos(p.yaw), s = std::sin(p.yaw);
  return {c, -s, 0, p.sensor.x, s, c, 0, p.sensor.y, 0, 0, 1, p.sensor.z, 0, 0, 0, 1};
}

void SequenceSimulator::render(int64_t index, Frame& out) {
  COMAC_CHECK(index >= 0 && index < spec_.frames, "sequence ", spec_.name, ": frame ", index, " out of range [0, ",
              spec_.frames, ")");
  const EgoPose p = pose(index);
  const uint64_t frame_seed = hash3(spec_.seed, static_cast<uint64_t>(first_frame_ + index), 0xf4a3e);
  // LiDAR.
  cast_lidar(returns_, lidar_slots_, lidar_valid_, scene_, lidar_, camera_, projection_, cond_, p, frame_seed);
  const int64_t n = static_cast<int64_t>(returns_.size());
  ensure(out.points, {n, 4});
  ensure(out.pixels, {n, 2});
  ensure(out.labels, {n});
  ensure(out.raw_labels, {n});
  for (int64_t i = 0; i < n; ++i) {
    const LidarPoint& q = returns_[i];
    float* pt = out.points.data() + 4 * i;
    pt[0] = q.x, pt[1] = q.y, pt[2] = q.z, pt[3] = q.intensity;
    out.pixels[2 * i] = q.row;
    out.pixels[2 * i + 1] = q.col;
    out.raw_labels[i] = q.raw;
    out.labels[i] = classes_->map_raw(static_cast<uint32_t>(q.raw));
  }
  // Camera.
  const int64_t H = camera_.height, W = camera_.width;
  ensure(out.image, {3, H, W});
  ensure(out.label_image, {H, W});
  ensure(out.depth, {H, W});
  make_lighting(lighting_, cond_, style_, scene_, p.sensor, p.yaw, spec_.seed);
  raw_label_image_.resize(static_cast<size_t>(H * W));
  render_camera(out.image.data(), raw_label_image_.data(), out.depth.data(), camera_scratch_, scene_, lighting_,
                camera_, p, cond_, frame_seed);
  for (int64_t i = 0; i < H * W; ++i) out.label_image[i] = classes_->map_raw(static_cast<uint32_t>(raw_label_image_[i]));
  out.height = H;
  out.width = W;
  out.sequence = spec_.name;
  out.index = index;
  out.pose = world_from_lidar(p);
  out.has_pose = true;
}

}  // namespace comac::data::sim
