// The KITTI calibration parser (CalibFile) and both layouts' readers on top of it.
#include <cstddef>
#include <cstdint>
#include <string>

#include "comac/data/kitti/calib.h"
#include "tensor/error.h"

using namespace comac;
using namespace comac::data;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    kitti::CalibFile f = kitti::CalibFile::parse(text, "fuzz_calib.txt");
    try {
      kitti::odometry_calib(f).projection();
    } catch (const Error&) {
    }
    kitti::object_calib(f).projection();
  } catch (const Error&) {
  }
  return 0;
}
