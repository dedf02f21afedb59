// The stream config parser (data::parse_stream_config): any text is a config or a comac::Error,
// and a config written back with to_text reads back equal.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "comac/data/stream_config.h"
#include "tensor/error.h"

using namespace comac;
using namespace comac::data;

namespace {
bool same_float(float a, float b) { return (std::isnan(a) && std::isnan(b)) || a == b; }
bool same(const SequenceSpec& a, const SequenceSpec& b) {
  return a.name == b.name && a.seed == b.seed && a.frames == b.frames && a.part == b.part && a.parts == b.parts &&
         a.conditions == b.conditions && a.style == b.style && a.lidar == b.lidar && a.camera == b.camera &&
         a.step == b.step && a.path == b.path && a.lidar_beams == b.lidar_beams &&
         same_float(a.lidar_top, b.lidar_top) && same_float(a.lidar_bottom, b.lidar_bottom) &&
         a.lidar_step == b.lidar_step && a.lidar_height == b.lidar_height && a.lidar_range == b.lidar_range;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  StreamConfig c;
  try {
    c = parse_stream_config(text, "fuzz.stream");
  } catch (const Error&) {
    return 0;
  }
  StreamConfig d;
  try {
    d = parse_stream_config(to_text(c), "written");
  } catch (const Error&) {
    __builtin_trap();  // what to_text wrote must read back
  }
  bool ok = c.name == d.name && c.classes == d.classes && c.width == d.width && c.height == d.height &&
            c.sequences.size() == d.sequences.size();
  for (size_t i = 0; ok && i < c.sequences.size(); ++i) ok = same(c.sequences[i], d.sequences[i]);
  if (!ok) __builtin_trap();
  return 0;
}
