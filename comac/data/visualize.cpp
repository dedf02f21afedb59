#include "comac/data/visualize.h"

#include <algorithm>

#include "tensor/error.h"

namespace comac::data {

namespace {
constexpr Rgb8 kIgnoredPoint{160, 160, 160};
}

Rgb8Image label_image_rgb(const IntTensor& li, const ClassSet& classes) {
  COMAC_CHECK(li.defined() && li.dim() == 2, "label image: expected [H, W]");
  Rgb8Image out;
  out.height = li.size(0);
  out.width = li.size(1);
  out.rgb.resize(static_cast<size_t>(3 * out.height * out.width));
  for (int64_t i = 0; i < out.height * out.width; ++i) {
    Rgb8 c = classes.colour(li[i]);
    out.rgb[3 * i] = c.r, out.rgb[3 * i + 1] = c.g, out.rgb[3 * i + 2] = c.b;
  }
  return out;
}

std::vector<Rgb8> point_colours(const IntTensor& cls, int64_t n, const ClassSet& classes) {
  std::vector<Rgb8> c(static_cast<size_t>(n), kIgnoredPoint);
  if (cls.defined())
    for (int64_t i = 0; i < n; ++i)
      if (cls[i] >= 0) c[i] = classes.colour(cls[i]);
  return c;
}

Rgb8Image overlay_points(const Frame& f, const IntTensor& cls, const ClassSet& classes) {
  Rgb8Image out;
  if (f.image.defined()) {
    out = to_rgb8(f.image, "overlay of " + f.sequence);
    for (auto& v : out.rgb) v = static_cast<uint8_t>(v / 2);
  } else {
    out.height = f.height;
    out.width = f.width;
    out.rgb.assign(static_cast<size_t>(3 * out.height * out.width), 0);
  }
  const int64_t n = f.num_points();
  std::vector<Rgb8> colours = point_colours(cls, n, classes);
  const int64_t dot = out.width >= 400 ? 2 : 1;  // dots stay apart on small images
  for (int64_t i = 0; i < n; ++i) {
    const int64_t r0 = f.pixels[2 * i], c0 = f.pixels[2 * i + 1];
    for (int64_t r = r0; r <= std::min(out.height - 1, r0 + dot - 1); ++r)
      for (int64_t c = c0; c <= std::min(out.width - 1, c0 + dot - 1); ++c) {
        uint8_t* px = out.at(r, c);
        px[0] = colours[i].r, px[1] = colours[i].g, px[2] = colours[i].b;
      }
  }
  return out;
}

}  // namespace comac::data
