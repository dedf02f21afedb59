#include "comac/data/kitti/poses.h"

#include <cstdio>
#include <memory>

#include "comac/data/kitti/number_line.h"
#include "tensor/error.h"
#include "tensor/file_io.h"

namespace comac::data::kitti {

std::vector<Mat34> read_camera_poses(const std::string& path) {
  return parse_camera_poses(read_file(path, "poses"), path);
}

std::vector<Mat34> parse_camera_poses(const std::string& text, const std::string& path) {
  std::vector<Mat34> poses;
  size_t start = 0;
  int64_t lineno = 0;
  while (start < text.size()) {
    size_t stop = text.find('\n', start);
    if (stop == std::string::npos) stop = text.size();
    ++lineno;
    const std::string where = str("poses ", path, ":", lineno);
    std::vector<double> v = parse_number_line(text.data() + start, text.data() + stop, where);
    COMAC_CHECK(v.size() == 12, where, ": ", v.size(), " numbers, expected the 12 of a 3 x 4 pose");
    Mat34 m{};
    for (int i = 0; i < 12; ++i) m[i] = v[i];
    poses.push_back(m);
    start = stop + 1;
  }
  return poses;
}

Mat44 lidar_pose(const Mat34& camera_pose, const Mat44& velo_to_cam) {
  return mul44(affine_inverse(velo_to_cam, "calibration Tr"), mul44(mat44_from_34(camera_pose), velo_to_cam));
}

Mat34 camera_pose(const Mat44& lidar_pose, const Mat44& velo_to_cam) {
  const Mat44 m = mul44(velo_to_cam, mul44(lidar_pose, affine_inverse(velo_to_cam, "calibration Tr")));
  Mat34 r{};
  for (int i = 0; i < 12; ++i) r[i] = m[i];
  return r;
}

void append_camera_pose(const std::string& path, const Mat34& pose) {
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "a"), &std::fclose);
  COMAC_CHECK(f, "poses ", path, ": cannot open for writing");
  for (int i = 0; i < 12; ++i) std::fprintf(f.get(), i ? " %.17g" : "%.17g", pose[i]);
  std::fprintf(f.get(), "\n");
  COMAC_CHECK(std::ferror(f.get()) == 0, "poses ", path, ": write failed");
}

}  // namespace comac::data::kitti
