// PNG files through libpng's simplified API: RGB images (8 bit) and 16-bit grey label images.
// Every failure (missing, unreadable, corrupt, wrong kind) is a comac::Error naming the file.
// A header that claims more pixels than the limit (8192 x 8192) or than the file's bytes can
// hold is rejected before anything is allocated for it.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "tensor/tensor.h"

namespace comac::data {

// An 8-bit interleaved RGB picture (row-major, 3 bytes a pixel).
struct Rgb8Image {
  int64_t width = 0, height = 0;
  std::vector<uint8_t> rgb;
  uint8_t* at(int64_t row, int64_t col) { return rgb.data() + 3 * (row * width + col); }
  const uint8_t* at(int64_t row, int64_t col) const { return rgb.data() + 3 * (row * width + col); }
};

// Reads any PNG (grey, palette, alpha, 16 bit: converted to 8-bit RGB).
Rgb8Image read_png_rgb8(const std::string& path);
// The same as a [3, H, W] float tensor in [0, 1] (value / 255, exact for 8-bit data).
Tensor read_png_image(const std::string& path);
void write_png_rgb8(const std::string& path, const Rgb8Image& image);
// The same from the bytes of a PNG file in memory; `what` names it in errors.
Rgb8Image decode_png_rgb8(const unsigned char* data, size_t size, const std::string& what);
Tensor decode_png_image(const unsigned char* data, size_t size, const std::string& what);
// Writes a [3, H, W] image with values in [0, 1] (rounded to 8 bits); a non-finite or
// out-of-range value is a comac::Error naming the file and the element.
void write_png_image(const std::string& path, const Tensor& image);
// Rgb8Image <-> [3, H, W] float conversions (value / 255 and round(value * 255)).
Rgb8Image to_rgb8(const Tensor& image, const std::string& what);
Tensor from_rgb8(const Rgb8Image& image);

// 16-bit grey images (label images as raw ids); read_png_gray16 rejects files that are not
// single-channel 16-bit.
struct Gray16Image {
  int64_t width = 0, height = 0;
  std::vector<uint16_t> values;
};
Gray16Image read_png_gray16(const std::string& path);
Gray16Image decode_png_gray16(const unsigned char* data, size_t size, const std::string& what);
void write_png_gray16(const std::string& path, const Gray16Image& image);

}  // namespace comac::data
