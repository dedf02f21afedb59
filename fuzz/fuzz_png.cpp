// The PNG path: any PNG to 8-bit RGB (and to the [3, H, W] float image), and the 16-bit grey
// label images. libpng itself is not instrumented, so its chunk CRCs would stop almost every
// mutation: each input is decoded as it is and once more with the CRC of every complete chunk
// recomputed, so that mutated headers (sizes, bit depths, colour types) reach the decoder.
#include <zlib.h>

#include <cstddef>
#include <cstdint>
#include <vector>

#include "comac/data/io/png.h"
#include "tensor/error.h"

using namespace comac;
using namespace comac::data;

namespace {
void decode(const unsigned char* data, size_t size) {
  try {
    Rgb8Image img = decode_png_rgb8(data, size, "fuzz.png");
    // The decoder's size must agree with the header it reported.
    if (img.rgb.size() != static_cast<size_t>(3 * img.width * img.height)) __builtin_trap();
    Tensor t = decode_png_image(data, size, "fuzz.png");
    if (t.size(1) != img.height || t.size(2) != img.width) __builtin_trap();
  } catch (const Error&) {
  }
  try {
    Gray16Image g = decode_png_gray16(data, size, "fuzz.png");
    if (g.values.size() != static_cast<size_t>(g.width * g.height)) __builtin_trap();
  } catch (const Error&) {
  }
}

uint32_t be32(const unsigned char* p) { return uint32_t{p[0]} << 24 | uint32_t{p[1]} << 16 | uint32_t{p[2]} << 8 | p[3]; }

// Rewrites the CRC of each complete chunk after the 8-byte signature.
void fix_crcs(std::vector<unsigned char>& b) {
  size_t pos = 8;
  while (pos + 12 <= b.size()) {
    const uint64_t len = be32(&b[pos]);
    if (len > b.size() - pos - 12) break;
    const uLong crc = crc32(crc32(0L, nullptr, 0), &b[pos + 4], static_cast<uInt>(len + 4));
    unsigned char* c = &b[pos + 8 + len];
    c[0] = static_cast<unsigned char>(crc >> 24);
    c[1] = static_cast<unsigned char>(crc >> 16);
    c[2] = static_cast<unsigned char>(crc >> 8);
    c[3] = static_cast<unsigned char>(crc);
    pos += 12 + len;
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  decode(data, size);
  std::vector<unsigned char> fixed(data, data + size);
  fix_crcs(fixed);
  decode(fixed.data(), fixed.size());
  return 0;
}
