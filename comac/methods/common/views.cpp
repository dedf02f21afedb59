#include "comac/methods/common/views.h"

#include <cmath>

#include "autograd/ops/resize.h"

namespace comac::methods {

ImageView resized_view(const Tensor& image, const IntTensor& pixels, double s) {
  check_ndim(image, 3, "resized_view image");
  COMAC_CHECK(s > 0.0, "resized_view: factor ", s, " must be positive");
  ImageView v;
  v.image = ag::resize_image_bilinear(image, s);
  const int64_t H = image.size(1), W = image.size(2), H2 = v.image.size(1), W2 = v.image.size(2);
  v.pixels = IntTensor::empty(pixels.shape());
  for (int64_t i = 0; i < pixels.size(0); ++i) {
    // floor(row * H'/H) < H' for row < H: always inside the resized image.
    v.pixels[2 * i] = static_cast<int32_t>((static_cast<int64_t>(pixels[2 * i]) * H2) / H);
    v.pixels[2 * i + 1] = static_cast<int32_t>((static_cast<int64_t>(pixels[2 * i + 1]) * W2) / W);
  }
  return v;
}

Tensor rotated_points(const Tensor& points, double degrees) {
  check_ndim(points, 2, "rotated_points");
  const double a = degrees * M_PI / 180.0, c = std::cos(a), s = std::sin(a);
  const int64_t n = points.size(0), C = points.size(1);
  Tensor out = points.clone();
  for (int64_t i = 0; i < n; ++i) {
    const float x = points[i * C], y = points[i * C + 1];
    out[i * C] = static_cast<float>(c * x - s * y);
    out[i * C + 1] = static_cast<float>(s * x + c * y);
  }
  return out;
}

std::vector<double> even_resize_factors(int n) {
  std::vector<double> f;
  for (int i = 0; i < n; ++i) f.push_back(0.5 + 0.5 * i / n);
  return f;
}

std::vector<double> even_rotation_angles(int n) {
  std::vector<double> f;
  for (int i = 1; i <= n; ++i) f.push_back(360.0 * i / (n + 1));
  return f;
}

}  // namespace comac::methods
