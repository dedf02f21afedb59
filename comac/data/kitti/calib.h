// KITTI calibration files ("KEY: v1 v2 ..." per line): the odometry / SemanticKITTI calib.txt
// (P0..P3, Tr) and the object-detection calib/NNNNNN.txt (P0..P3, R0_rect, Tr_velo_to_cam).
#pragma once
#include <array>
#include <map>
#include <string>
#include <vector>

namespace comac::data::kitti {

using Mat34 = std::array<double, 12>;  // row-major 3 x 4
using Mat44 = std::array<double, 16>;  // row-major 4 x 4

Mat44 mat44_identity();
Mat44 mat44_from_34(const Mat34& m);  // appends the row 0 0 0 1
Mat44 mat44_from_33(const std::array<double, 9>& r);
Mat44 mul44(const Mat44& a, const Mat44& b);
Mat34 mul34_44(const Mat34& a, const Mat44& b);

// All "KEY: numbers" lines of a file. Malformed lines are comac::Errors naming file and line.
class CalibFile {
 public:
  static CalibFile read(const std::string& path);
  // The same from the text of a file; `path` only names it in errors.
  static CalibFile parse(const std::string& text, const std::string& path);
  bool has(const std::string& key) const { return values_.count(key) != 0; }
  // The values of `key`, which must be exactly `count` numbers; a missing key or a wrong count
  // is a comac::Error naming the file and the key.
  std::vector<double> get(const std::string& key, size_t count) const;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::map<std::string, std::vector<double>> values_;
};

// The calibration a frame needs: the camera projection and LiDAR -> camera transform.
struct Calib {
  Mat34 P2{};           // rectified camera 2 projection
  Mat44 velo_to_cam{};  // LiDAR -> (rectified) camera 0, including R0_rect where the layout has it
  // P2 * velo_to_cam: LiDAR point [x y z 1] -> homogeneous pixel [u w, v w, w].
  Mat34 projection() const { return mul34_44(P2, velo_to_cam); }
};

Calib read_odometry_calib(const std::string& path);  // calib.txt: P2, Tr
Calib read_object_calib(const std::string& path);    // P2, R0_rect, Tr_velo_to_cam
Calib odometry_calib(const CalibFile& f);
Calib object_calib(const CalibFile& f);
// Writes a SemanticKITTI calib.txt (P0..P3 = P2, Tr) with round-trip exact numbers.
void write_odometry_calib(const std::string& path, const Calib& calib);

}  // namespace comac::data::kitti
