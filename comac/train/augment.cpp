#include "comac/train/augment.h"

#include <algorithm>
#include <cmath>

#include "comac/data/crop.h"

namespace comac::train {

void color_jitter(Tensor& image, float strength, Rng& rng) {
  if (strength <= 0.0f) return;
  check_ndim(image, 3, "color_jitter image");
  const int64_t hw = image.size(1) * image.size(2);
  float* p = image.data();
  auto factor = [&] { return rng.uniform(1.0f - strength, 1.0f + strength); };
  const float b = factor(), c = factor(), s = factor();
  for (int64_t i = 0; i < 3 * hw; ++i) p[i] *= b;  // brightness
  double mean = 0.0;                                // contrast: blend with the mean grey
  for (int64_t i = 0; i < hw; ++i) mean += 0.299 * p[i] + 0.587 * p[hw + i] + 0.114 * p[2 * hw + i];
  const float m = static_cast<float>(mean / std::max<int64_t>(hw, 1));
  for (int64_t i = 0; i < 3 * hw; ++i) p[i] = m + c * (p[i] - m);
  for (int64_t i = 0; i < hw; ++i) {  // saturation: blend with the pixel's grey
    const float g = 0.299f * p[i] + 0.587f * p[hw + i] + 0.114f * p[2 * hw + i];
    for (int ch = 0; ch < 3; ++ch) p[ch * hw + i] = g + s * (p[ch * hw + i] - g);
  }
  // Colour values are intensities in [0, 1], as torchvision's jitter keeps them.
  for (int64_t i = 0; i < 3 * hw; ++i) p[i] = std::min(1.0f, std::max(0.0f, p[i]));
}

data::Frame augment_frame_2d(const data::Frame& in, const Augment2D& a, Rng& rng) {
  data::Frame f = in;
  if (a.crop_w > 0 && a.crop_h > 0 && (in.width != a.crop_w || in.height != a.crop_h))
    f = data::bottom_crop(in, rng.uniform(), a.crop_w, a.crop_h);
  else
    f.image = in.image.clone();
  if (rng.uniform() < a.hflip) {
    const int64_t H = f.height, W = f.width;
    Tensor img = Tensor::empty(f.image.shape());
    for (int64_t c = 0; c < 3; ++c)
      for (int64_t y = 0; y < H; ++y)
        for (int64_t x = 0; x < W; ++x) img[(c * H + y) * W + x] = f.image[(c * H + y) * W + (W - 1 - x)];
    f.image = img;
    if (f.label_image.defined()) {
      IntTensor li = IntTensor::empty(f.label_image.shape());
      for (int64_t y = 0; y < H; ++y)
        for (int64_t x = 0; x < W; ++x) li[y * W + x] = f.label_image[y * W + (W - 1 - x)];
      f.label_image = li;
    }
    IntTensor px = f.pixels.clone();
    for (int64_t i = 0; i < px.size(0); ++i) px[2 * i + 1] = static_cast<int32_t>(W - 1 - px[2 * i + 1]);
    f.pixels = px;
  }
  color_jitter(f.image, a.jitter, rng);
  return f;
}

Tensor augment_points(const Tensor& points, const Augment3D& a, Rng& rng) {
  check_ndim(points, 2, "augment_points points");
  COMAC_CHECK(points.size(1) >= 3, "augment_points: points shape ", points.shape().str(), ", need x y z");
  double R[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R[i][j] = (i == j ? 1.0 : 0.0) + a.rotation_noise * rng.normal();
  if (rng.uniform() < a.flip_y) R[1][1] *= -1.0;
  if (a.rotate_z) {
    const double t = 2.0 * M_PI * rng.uniform_double(), c = std::cos(t), s = std::sin(t);
    const double Rz[3][3] = {{c, -s, 0}, {s, c, 0}, {0, 0, 1}};
    double M[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) M[i][j] = R[i][0] * Rz[0][j] + R[i][1] * Rz[1][j] + R[i][2] * Rz[2][j];
    std::copy(&M[0][0], &M[0][0] + 9, &R[0][0]);
  }
  const int64_t n = points.size(0), C = points.size(1);
  Tensor out = points.clone();
  for (int64_t i = 0; i < n; ++i) {
    const float* p = points.data() + i * C;
    float* q = out.data() + i * C;
    for (int j = 0; j < 3; ++j) q[j] = static_cast<float>(p[0] * R[0][j] + p[1] * R[1][j] + p[2] * R[2][j]);
  }
  return out;
}

void random_offset(float offset[3], const Tensor& points, float scale, int64_t full_scale, Rng& rng) {
  const int64_t n = points.size(0), C = points.size(1);
  for (int j = 0; j < 3; ++j) {
    float lo = INFINITY, hi = -INFINITY;
    for (int64_t i = 0; i < n; ++i) {
      lo = std::min(lo, points[i * C + j] * scale);
      hi = std::max(hi, points[i * C + j] * scale);
    }
    const float extent = n ? hi - lo : 0.0f;
    offset[j] = std::max(0.0f, static_cast<float>(full_scale) - extent - 0.001f) * rng.uniform();
  }
}

}  // namespace comac::train
