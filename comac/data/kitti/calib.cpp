#include "comac/data/kitti/calib.h"

#include <cstdio>
#include <memory>
#include <sstream>

#include "comac/data/kitti/number_line.h"
#include "tensor/error.h"
#include "tensor/file_io.h"

namespace comac::data::kitti {

CalibFile CalibFile::read(const std::string& path) {
  return parse(read_file(path, "calibration"), path);
}

CalibFile CalibFile::parse(const std::string& text, const std::string& path) {
  std::istringstream in(text);
  CalibFile f;
  f.path_ = path;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    size_t colon = line.find(':');
    COMAC_CHECK(colon != std::string::npos, "calibration ", path, ":", lineno,
                ": expected 'KEY: numbers', got '", line, "'");
    std::string key = line.substr(0, colon);
    while (!key.empty() && (key.back() == ' ' || key.back() == '\t')) key.pop_back();
    while (!key.empty() && (key.front() == ' ' || key.front() == '\t')) key.erase(key.begin());
    COMAC_CHECK(!key.empty(), "calibration ", path, ":", lineno, ": empty key");
    std::vector<double> vals = parse_number_line(line.c_str() + colon + 1, line.c_str() + line.size(),
                                                 str("calibration ", path, ":", lineno, ": key ", key));
    COMAC_CHECK(!f.values_.count(key), "calibration ", path, ":", lineno, ": key ", key,
                " appears twice");
    f.values_[key] = std::move(vals);
  }
  return f;
}

std::vector<double> CalibFile::get(const std::string& key, size_t count) const {
  auto it = values_.find(key);
  COMAC_CHECK(it != values_.end(), "calibration ", path_, ": missing key ", key);
  COMAC_CHECK(it->second.size() == count, "calibration ", path_, ": key ", key, " has ",
              it->second.size(), " numbers, expected ", count);
  return it->second;
}

namespace {
Mat34 to34(const std::vector<double>& v) {
  Mat34 m{};
  for (int i = 0; i < 12; ++i) m[i] = v[i];
  return m;
}
}  // namespace

Calib read_odometry_calib(const std::string& path) { return odometry_calib(CalibFile::read(path)); }
Calib read_object_calib(const std::string& path) { return object_calib(CalibFile::read(path)); }

Calib odometry_calib(const CalibFile& f) {
  Calib c;
  c.P2 = to34(f.get("P2", 12));
  c.velo_to_cam = mat44_from_34(to34(f.get("Tr", 12)));
  return c;
}

Calib object_calib(const CalibFile& f) {
  Calib c;
  c.P2 = to34(f.get("P2", 12));
  std::vector<double> r = f.get("R0_rect", 9);
  std::array<double, 9> r9{};
  for (int i = 0; i < 9; ++i) r9[i] = r[i];
  c.velo_to_cam = mul44(mat44_from_33(r9), mat44_from_34(to34(f.get("Tr_velo_to_cam", 12))));
  return c;
}

void write_odometry_calib(const std::string& path, const Calib& calib) {
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "w"), &std::fclose);
  COMAC_CHECK(f, "calibration ", path, ": cannot open for writing");
  auto row = [&](const char* key, const double* v) {
    std::fprintf(f.get(), "%s:", key);
    for (int i = 0; i < 12; ++i) std::fprintf(f.get(), " %.17g", v[i]);  // %.17g: exact round trip
    std::fprintf(f.get(), "\n");
  };
  for (const char* key : {"P0", "P1", "P2", "P3"}) row(key, calib.P2.data());
  row("Tr", calib.velo_to_cam.data());  // the first 12 entries: the 3 x 4 top
  COMAC_CHECK(std::ferror(f.get()) == 0, "calibration ", path, ": write failed");
}

}  // namespace comac::data::kitti
