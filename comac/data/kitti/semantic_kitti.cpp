#include "comac/data/kitti/semantic_kitti.h"

#include <cstdio>
#include <filesystem>

#include "comac/data/io/png.h"
#include "comac/data/geometry/projection.h"
#include "comac/data/kitti/poses.h"
#include "comac/data/kitti/scan_files.h"
#include "tensor/error.h"

namespace fs = std::filesystem;

namespace comac::data::kitti {

std::string frame_file(int64_t index, const char* ext) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%06lld.%s", static_cast<long long>(index), ext);
  return buf;
}

void fill_points_in_view(Frame& frame, const Tensor& scan, const std::vector<uint32_t>* raw_ids,
                         const Mat34& projection, int64_t height, int64_t width, const ClassSet& classes,
                         const std::string& what) {
  COMAC_CHECK(scan.dim() == 2 && scan.size(1) == 4, what, ": scan must be [N, 4], got ", scan.shape().str());
  const int64_t n_all = scan.size(0);
  COMAC_CHECK(!raw_ids || static_cast<int64_t>(raw_ids->size()) == n_all, what, ": ", raw_ids->size(),
              " labels for ", n_all, " points");
  std::vector<ProjectedPoint> kept;
  project_points(kept, scan.data(), n_all, 4, projection, height, width, what.c_str());
  const int64_t n = static_cast<int64_t>(kept.size());
  frame.points = Tensor::empty({n, 4});
  frame.pixels = IntTensor::empty({n, 2});
  for (int64_t i = 0; i < n; ++i) {
    for (int c = 0; c < 4; ++c) frame.points[4 * i + c] = scan[4 * kept[i].index + c];
    frame.pixels[2 * i] = kept[i].row;
    frame.pixels[2 * i + 1] = kept[i].col;
  }
  if (raw_ids) {
    frame.raw_labels = IntTensor::empty({n});
    frame.labels = IntTensor::empty({n});
    for (int64_t i = 0; i < n; ++i) {
      uint32_t raw = (*raw_ids)[kept[i].index];
      frame.raw_labels[i] = static_cast<int32_t>(raw);
      frame.labels[i] = classes.map_raw(raw);
    }
  } else {
    frame.raw_labels = IntTensor();
    frame.labels = IntTensor();
  }
  frame.height = height;
  frame.width = width;
}

int64_t count_sequence_frames(const std::string& sequence_dir) {
  const std::string velodyne_dir = sequence_dir + "/velodyne";
  COMAC_CHECK(fs::is_directory(velodyne_dir), "SemanticKITTI sequence: no folder ", velodyne_dir);
  int64_t n = 0;
  while (fs::exists(velodyne_dir + "/" + frame_file(n, "bin"))) ++n;
  return n;
}

SemanticKittiSequence::SemanticKittiSequence(std::string dir, const ClassSet& classes, std::string name,
                                             ImageSize no_image_size)
    : dir_(std::move(dir)), name_(std::move(name)), classes_(&classes), no_image_size_(no_image_size) {
  if (name_.empty()) name_ = fs::path(dir_).filename().string();
  calib_ = read_odometry_calib(dir_ + "/calib.txt");
  num_frames_ = count_sequence_frames(dir_);
  const std::string poses = dir_ + "/poses.txt";
  if (fs::exists(poses)) {
    std::vector<Mat34> cam = read_camera_poses(poses);
    COMAC_CHECK(static_cast<int64_t>(cam.size()) >= num_frames_, "poses ", poses, ": ", cam.size(),
                " lines for the ", num_frames_, " frames of the sequence (one pose per frame)");
    poses_.reserve(static_cast<size_t>(num_frames_));
    for (int64_t i = 0; i < num_frames_; ++i) poses_.push_back(lidar_pose(cam[i], calib_.velo_to_cam));
  }
}

void SemanticKittiSequence::load(int64_t index, Frame& out) const {
  COMAC_CHECK(index >= 0 && index < num_frames_, "SemanticKITTI sequence ", dir_, ": frame ", index,
              " out of range [0, ", num_frames_, ")");
  const std::string bin = dir_ + "/velodyne/" + frame_file(index, "bin");
  Tensor scan = read_velodyne(bin);
  const std::string label_path = dir_ + "/labels/" + frame_file(index, "label");
  std::vector<uint32_t> raw;
  const bool has_labels = fs::exists(label_path);
  if (has_labels) raw = read_labels(label_path, scan.size(0));
  const std::string png = dir_ + "/image_2/" + frame_file(index, "png");
  int64_t H = no_image_size_.height, W = no_image_size_.width;
  if (fs::exists(png)) {
    out.image = read_png_image(png);
    H = out.image.size(1);
    W = out.image.size(2);
  } else {
    out.image = Tensor();
  }
  fill_points_in_view(out, scan, has_labels ? &raw : nullptr, calib_.projection(), H, W, *classes_, bin);
  const std::string label_png = dir_ + "/image_labels/" + frame_file(index, "png");
  out.label_image = IntTensor();
  if (fs::exists(label_png)) {
    Gray16Image g = read_png_gray16(label_png);
    COMAC_CHECK(g.height == H && g.width == W, "label image ", label_png, ": ", g.width, " x ", g.height,
                " for an image of ", W, " x ", H);
    out.label_image = IntTensor::empty({H, W});
    for (int64_t i = 0; i < H * W; ++i) out.label_image[i] = classes_->map_raw(g.values[i]);
  }
  out.depth = Tensor();
  out.sequence = name_;
  out.index = index;
  out.has_pose = !poses_.empty();
  out.pose = out.has_pose ? poses_[index] : mat44_identity();
}

void SemanticKittiWriter::write(const Frame& frame, const Calib& calib, const ClassSet& classes) {
  COMAC_CHECK(!frame.sequence.empty(), "SemanticKITTI writer: frame ", frame.index, " has no sequence name");
  const std::string dir = sequence_dir(frame.sequence);
  if (frame.sequence != last_sequence_) {
    for (const char* sub : {"velodyne", "labels", "image_2", "image_labels"}) fs::create_directories(dir + "/" + sub);
    write_odometry_calib(dir + "/calib.txt", calib);
    fs::remove(dir + "/poses.txt");
    poses_written_ = 0;
    last_sequence_ = frame.sequence;
  }
  if (frame.has_pose) {
    COMAC_CHECK(frame.index == poses_written_, "SemanticKITTI writer: frame ", frame.index, " of sequence ",
                frame.sequence, " has a pose, but poses.txt holds the ", poses_written_,
                " frames before it: frames with poses are written in order from 0");
    append_camera_pose(dir + "/poses.txt", camera_pose(frame.pose, calib.velo_to_cam));
    ++poses_written_;
  }
  write_velodyne(dir + "/velodyne/" + frame_file(frame.index, "bin"), frame.points);
  const int64_t n = frame.num_points();
  if (frame.labels.defined() || frame.raw_labels.defined()) {
    std::vector<uint32_t> raw(static_cast<size_t>(n));
    for (int64_t i = 0; i < n; ++i) {
      if (frame.raw_labels.defined()) {
        raw[i] = static_cast<uint32_t>(frame.raw_labels[i]);
      } else {
        int32_t c = frame.labels[i];
        raw[i] = c >= 0 && c < kNumClasses ? classes.canonical[c] : 0u;
      }
    }
    write_labels(dir + "/labels/" + frame_file(frame.index, "label"), raw);
  }
  if (frame.image.defined()) write_png_image(dir + "/image_2/" + frame_file(frame.index, "png"), frame.image);
  if (frame.label_image.defined()) {
    Gray16Image g;
    g.height = frame.label_image.size(0);
    g.width = frame.label_image.size(1);
    g.values.resize(static_cast<size_t>(g.height * g.width));
    for (int64_t i = 0; i < g.height * g.width; ++i) {
      int32_t c = frame.label_image[i];
      g.values[i] = static_cast<uint16_t>(c >= 0 && c < kNumClasses ? classes.canonical[c] : 0u);
    }
    write_png_gray16(dir + "/image_labels/" + frame_file(frame.index, "png"), g);
  }
}

}  // namespace comac::data::kitti
