#include "comac/data/io/png.h"

#include <png.h>

#include <cmath>
#include <cstring>

#include "tensor/error.h"
#include "tensor/file_io.h"

namespace comac::data {

namespace {

constexpr uint64_t kMaxPixels = uint64_t{1} << 26;  // 8192 x 8192

// Opens the PNG bytes with the simplified API; on failure throws with libpng's own message.
// Then bounds the header's size: deflate expands at most 1032:1 and a PNG row holds at least
// ceil(width / 8) + 1 bytes (1-bit pixels and the filter byte), so a header that claims more
// pixels than the data could hold is an error before the output buffer is allocated.
void begin_read(png_image& img, const unsigned char* data, size_t size, const std::string& path) {
  std::memset(&img, 0, sizeof(img));
  img.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&img, data, size)) {
    std::string msg = img.message;
    png_image_free(&img);
    throw Error(str("PNG ", path, ": cannot read (", msg, ")"));
  }
  const uint64_t w = img.width, h = img.height;
  if (w * h > kMaxPixels || h * ((w + 7) / 8 + 1) > 1032 * uint64_t{size}) {
    png_image_free(&img);
    throw Error(str("PNG ", path, ": header claims ", w, " x ", h, " pixels, ",
                    w * h > kMaxPixels ? "more than the limit of 8192 x 8192"
                                       : str("more than its ", size, " bytes can hold (truncated or corrupt)")));
  }
}

void finish_read(png_image& img, void* buffer, const std::string& path) {
  if (!png_image_finish_read(&img, nullptr, buffer, 0, nullptr)) {
    std::string msg = img.message;
    png_image_free(&img);
    throw Error(str("PNG ", path, ": corrupt image data (", msg, ")"));
  }
}

// Writes a width x height buffer of `format` (a PNG_FORMAT_*).
void write(int64_t width, int64_t height, png_uint_32 format, const void* buffer, const std::string& path) {
  png_image img;
  std::memset(&img, 0, sizeof(img));
  img.version = PNG_IMAGE_VERSION;
  img.width = static_cast<png_uint_32>(width);
  img.height = static_cast<png_uint_32>(height);
  img.format = format;
  if (!png_image_write_to_file(&img, path.c_str(), 0, buffer, 0, nullptr)) {
    std::string msg = img.message;
    png_image_free(&img);
    throw Error(str("PNG ", path, ": cannot write (", msg, ")"));
  }
}

}  // namespace

Rgb8Image read_png_rgb8(const std::string& path) {
  std::vector<unsigned char> bytes = read_file_bytes(path, "PNG");
  return decode_png_rgb8(bytes.data(), bytes.size(), path);
}

Rgb8Image decode_png_rgb8(const unsigned char* data, size_t size, const std::string& path) {
  png_image img;
  begin_read(img, data, size, path);
  img.format = PNG_FORMAT_RGB;
  Rgb8Image out;
  out.width = img.width;
  out.height = img.height;
  out.rgb.resize(PNG_IMAGE_SIZE(img));
  finish_read(img, out.rgb.data(), path);
  return out;
}

Tensor from_rgb8(const Rgb8Image& image) {
  const int64_t H = image.height, W = image.width, HW = H * W;
  Tensor t = Tensor::empty({3, H, W});
  float* p = t.data();
  for (int64_t i = 0; i < HW; ++i)
    for (int c = 0; c < 3; ++c) p[c * HW + i] = image.rgb[3 * i + c] / 255.0f;
  return t;
}

Tensor read_png_image(const std::string& path) { return from_rgb8(read_png_rgb8(path)); }
Tensor decode_png_image(const unsigned char* data, size_t size, const std::string& what) {
  return from_rgb8(decode_png_rgb8(data, size, what));
}

Rgb8Image to_rgb8(const Tensor& image, const std::string& what) {
  COMAC_CHECK(image.defined() && image.dim() == 3 && image.size(0) == 3, what,
              ": expected a [3, H, W] image, got ",
              image.defined() ? image.shape().str() : std::string("an undefined tensor"));
  Rgb8Image out;
  out.height = image.size(1);
  out.width = image.size(2);
  const int64_t HW = out.height * out.width;
  out.rgb.resize(3 * HW);
  const float* p = image.data();
  for (int c = 0; c < 3; ++c)
    for (int64_t i = 0; i < HW; ++i) {
      float v = p[c * HW + i];
      COMAC_CHECK(std::isfinite(v) && v >= 0.0f && v <= 1.0f, what, ": value ", v, " at channel ", c,
                  ", row ", i / out.width, ", col ", i % out.width, " is outside [0, 1]");
      out.rgb[3 * i + c] = static_cast<uint8_t>(std::lround(v * 255.0f));
    }
  return out;
}

void write_png_rgb8(const std::string& path, const Rgb8Image& image) {
  COMAC_CHECK(image.width > 0 && image.height > 0 &&
                  image.rgb.size() == static_cast<size_t>(3 * image.width * image.height),
              "PNG ", path, ": image of ", image.width, " x ", image.height, " with ", image.rgb.size(),
              " bytes");
  write(image.width, image.height, PNG_FORMAT_RGB, image.rgb.data(), path);
}

void write_png_image(const std::string& path, const Tensor& image) {
  write_png_rgb8(path, to_rgb8(image, "PNG " + path));
}

Gray16Image read_png_gray16(const std::string& path) {
  std::vector<unsigned char> bytes = read_file_bytes(path, "PNG");
  return decode_png_gray16(bytes.data(), bytes.size(), path);
}

Gray16Image decode_png_gray16(const unsigned char* data, size_t size, const std::string& path) {
  png_image img;
  begin_read(img, data, size, path);
  // Only a file written as linear 16-bit grey reads back without conversion.
  if (img.format != PNG_FORMAT_LINEAR_Y) {
    png_image_free(&img);
    throw Error(str("PNG ", path, ": expected a 16-bit single-channel label image"));
  }
  Gray16Image out;
  out.width = img.width;
  out.height = img.height;
  out.values.resize(static_cast<size_t>(out.width * out.height));
  finish_read(img, out.values.data(), path);
  return out;
}

void write_png_gray16(const std::string& path, const Gray16Image& image) {
  COMAC_CHECK(image.width > 0 && image.height > 0 &&
                  image.values.size() == static_cast<size_t>(image.width * image.height),
              "PNG ", path, ": label image of ", image.width, " x ", image.height, " with ",
              image.values.size(), " values");
  write(image.width, image.height, PNG_FORMAT_LINEAR_Y, image.values.data(), path);
}

}  // namespace comac::data
