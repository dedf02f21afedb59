// The SemanticKITTI scan reader: a velodyne .bin, a .label file, the pair (whose counts may not
// match) and the projection of the scan's points into the image. Input: u16 little-endian
// length L of the .bin part, then L bytes of .bin (fewer if the input ends), then the .label.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "comac/data/classes.h"
#include "comac/data/kitti/scan_files.h"
#include "comac/data/kitti/semantic_kitti.h"
#include "tensor/error.h"

using namespace comac;
using namespace comac::data;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 2) return 0;
  size_t bin_len = data[0] | (size_t{data[1]} << 8);
  data += 2;
  size -= 2;
  if (bin_len > size) bin_len = size;
  const uint8_t* label = data + bin_len;
  const size_t label_len = size - bin_len;
  try {
    kitti::parse_labels(label, label_len, -1, "fuzz.label");
  } catch (const Error&) {
  }
  try {
    Tensor scan = kitti::parse_velodyne(data, bin_len, "fuzz.bin");
    std::vector<uint32_t> raw = kitti::parse_labels(label, label_len, scan.size(0), "fuzz.label");
    // A KITTI-like camera (P2 and Tr of sequence 00, rounded) on a small image.
    Calib calib;
    calib.P2 = {718.9, 0, 607.2, 45.4, 0, 718.9, 185.2, -0.1, 0, 0, 1, 0.004};
    calib.velo_to_cam = mat44_from_34({0, -1, 0, 0, 0, 0, -1, -0.08, 1, 0, 0, -0.27});
    Frame frame;
    kitti::fill_points_in_view(frame, scan, &raw, calib.projection(), 376, 1241, s2s_classes(), "fuzz.bin");
    kitti::fill_points_in_view(frame, scan, nullptr, calib.projection(), 16, 40, s2s_classes(), "fuzz.bin");
  } catch (const Error&) {
  }
  return 0;
}
