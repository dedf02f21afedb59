// KITTI calibration files ("KEY: v1 v2 ..." per line): the odometry / SemanticKITTI calib.txt
// (P0..P3, Tr) and the object-detection calib/NNNNNN.txt (P0..P3, R0_rect, Tr_velo_to_cam).
#pragma once
#include <array>
#include <map>
#include <string>
#include <vector>

#include "comac/data/geometry/camera_calib.h"

namespace comac::data::kitti {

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

Calib read_odometry_calib(const std::string& path);  // calib.txt: P2, Tr
Calib read_object_calib(const std::string& path);    // P2, R0_rect, Tr_velo_to_cam
Calib odometry_calib(const CalibFile& f);
Calib object_calib(const CalibFile& f);
// Writes a SemanticKITTI calib.txt (P0..P3 = P2, Tr) with round-trip exact numbers.
void write_odometry_calib(const std::string& path, const Calib& calib);

}  // namespace comac::data::kitti
