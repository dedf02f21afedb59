// KITTI odometry poses.txt: one line per frame, the 12 numbers of a row-major 3 x 4 transform
// from camera 0 of that frame to camera 0 of frame 0 (the sequence's world). A LiDAR pose is
// that transform conjugated by the calibration's Tr (LiDAR -> camera 0):
//   world_from_lidar = Tr^-1 * cam0_pose * Tr   (what SemanticKITTI's and Latte's loaders do).
#pragma once
#include <string>
#include <vector>

#include "comac/data/geometry/matrix.h"

namespace comac::data::kitti {

// The camera poses of a poses.txt; a line without exactly 12 finite numbers is a
// comac::Error naming the file and the line. Blank lines are errors too (they would shift
// every later frame's pose).
std::vector<Mat34> read_camera_poses(const std::string& path);
std::vector<Mat34> parse_camera_poses(const std::string& text, const std::string& path);

Mat44 lidar_pose(const Mat34& camera_pose, const Mat44& velo_to_cam);
// The inverse: the camera-0 pose to write for a LiDAR pose.
Mat34 camera_pose(const Mat44& lidar_pose, const Mat44& velo_to_cam);

// Appends one poses.txt line (%.17g: an exact round trip).
void append_camera_pose(const std::string& path, const Mat34& pose);

}  // namespace comac::data::kitti
