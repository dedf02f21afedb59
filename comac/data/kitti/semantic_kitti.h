// SemanticKITTI layout: dataset/sequences/XX/{velodyne/NNNNNN.bin, labels/NNNNNN.label,
// image_2/NNNNNN.png, calib.txt, poses.txt}. A frame keeps the points with x > 0 that project strictly
// inside the image (xMUDA's preprocessing), their (row, col) pixel, and their labels mapped
// to the benchmark's 11 classes. With a poses.txt (KITTI odometry, poses.h) each frame carries its
// LiDAR ego pose (Frame::pose). The writer writes any Frame in the same layout, so simulated
// streams and real data take the same path through the reader.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "comac/data/classes.h"
#include "comac/data/frame.h"
#include "comac/data/kitti/calib.h"

namespace comac::data::kitti {

struct ImageSize {
  int64_t height = 376, width = 1241;  // KITTI odometry sequences 00-02
};

// Keeps the points of `scan` [N, 4] that project into an H x W image with `projection`;
// fills frame.points, pixels and, when `raw_ids` is given (one per scan point), raw_labels
// and labels (through `classes`). `what` names the source in errors.
void fill_points_in_view(Frame& frame, const Tensor& scan, const std::vector<uint32_t>* raw_ids,
                         const Mat34& projection, int64_t height, int64_t width, const ClassSet& classes,
                         const std::string& what);

class SemanticKittiSequence {
 public:
  // dir: a sequence folder (.../sequences/XX). name: the Frame.sequence (default: the folder
  // name). `no_image_size`: the image size when image_2/ is absent (labels-only releases).
  SemanticKittiSequence(std::string dir, const ClassSet& classes, std::string name = "",
                        ImageSize no_image_size = {});
  // Frames 000000 .. num_frames()-1 (velodyne/*.bin numbered contiguously from 0).
  int64_t num_frames() const { return num_frames_; }
  void load(int64_t index, Frame& out) const;
  const Calib& calib() const { return calib_; }
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_, name_;
  const ClassSet* classes_;
  ImageSize no_image_size_;
  Calib calib_;
  std::vector<Mat44> poses_;  // world-from-LiDAR per frame; empty without a poses.txt
  int64_t num_frames_ = 0;
};

// Writes frames in the SemanticKITTI layout under root/sequences/<frame.sequence>/:
// velodyne (the in-view points), labels (raw ids: frame.raw_labels, or each class's canonical
// id), image_2, calib.txt (once per sequence), and, beyond SemanticKITTI, image_labels/
// NNNNNN.png (16-bit canonical raw ids of the label image) when the frame has one, and
// poses.txt (the camera-0 poses of the frames' LiDAR poses) when they have them: then a
// sequence's frames must come in order from 0, each with a pose.
class SemanticKittiWriter {
 public:
  explicit SemanticKittiWriter(std::string root) : root_(std::move(root)) {}
  void write(const Frame& frame, const Calib& calib, const ClassSet& classes);
  std::string sequence_dir(const std::string& sequence) const { return root_ + "/sequences/" + sequence; }

 private:
  std::string root_, last_sequence_;
  int64_t poses_written_ = 0;  // lines of the current sequence's poses.txt
};

std::string frame_file(int64_t index, const char* ext);  // "000042.bin"
// Frames of a sequence folder: velodyne/000000.bin, 000001.bin, ... up to the first gap.
int64_t count_sequence_frames(const std::string& sequence_dir);

}  // namespace comac::data::kitti
