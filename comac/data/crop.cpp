#include "comac/data/crop.h"

#include "tensor/error.h"

namespace comac::data {

CropWindow bottom_crop_window(int64_t height, int64_t width, float u, int64_t crop_w, int64_t crop_h) {
  COMAC_CHECK(height >= crop_h && width >= crop_w, "bottom crop: a ", crop_w, " x ", crop_h,
              " crop of a ", width, " x ", height, " image");
  COMAC_CHECK(u >= 0.0f && u < 1.0f, "bottom crop: u = ", u, " outside [0, 1)");
  CropWindow w;
  w.left = static_cast<int64_t>(u * static_cast<float>(width + 1 - crop_w));  // int() truncates, as Python
  w.top = height - crop_h;
  w.width = crop_w;
  w.height = crop_h;
  return w;
}

namespace {
template <class T>
BasicTensor<T> crop_plane(const BasicTensor<T>& src, int64_t planes, const CropWindow& w) {
  const int64_t H = src.size(src.dim() - 2), W = src.size(src.dim() - 1);
  BasicTensor<T> dst = src.dim() == 3 ? BasicTensor<T>::empty({planes, w.height, w.width})
                                      : BasicTensor<T>::empty({w.height, w.width});
  for (int64_t c = 0; c < planes; ++c)
    for (int64_t r = 0; r < w.height; ++r)
      for (int64_t k = 0; k < w.width; ++k)
        dst[(c * w.height + r) * w.width + k] = src[(c * H + r + w.top) * W + k + w.left];
  return dst;
}
}  // namespace

Frame crop_frame(const Frame& in, const CropWindow& w) {
  COMAC_CHECK(w.top >= 0 && w.left >= 0 && w.top + w.height <= in.height && w.left + w.width <= in.width,
              "crop of frame ", in.sequence, "/", in.index, ": window (top ", w.top, ", left ", w.left, ", ",
              w.width, " x ", w.height, ") outside its ", in.width, " x ", in.height, " image");
  Frame out;
  out.sequence = in.sequence;
  out.index = in.index;
  out.height = w.height;
  out.width = w.width;
  if (in.image.defined()) out.image = crop_plane(in.image, 3, w);
  if (in.label_image.defined()) out.label_image = crop_plane(in.label_image, 1, w);
  if (in.depth.defined()) out.depth = crop_plane(in.depth, 1, w);
  const int64_t n = in.num_points();
  int64_t kept = 0;
  for (int64_t i = 0; i < n; ++i) {
    int32_t r = in.pixels[2 * i], c = in.pixels[2 * i + 1];
    kept += r >= w.top && r < w.top + w.height && c >= w.left && c < w.left + w.width;
  }
  out.points = Tensor::empty({kept, 4});
  out.pixels = IntTensor::empty({kept, 2});
  if (in.labels.defined()) out.labels = IntTensor::empty({kept});
  if (in.raw_labels.defined()) out.raw_labels = IntTensor::empty({kept});
  int64_t j = 0;
  for (int64_t i = 0; i < n; ++i) {
    int32_t r = in.pixels[2 * i], c = in.pixels[2 * i + 1];
    if (!(r >= w.top && r < w.top + w.height && c >= w.left && c < w.left + w.width)) continue;
    for (int k = 0; k < 4; ++k) out.points[4 * j + k] = in.points[4 * i + k];
    out.pixels[2 * j] = static_cast<int32_t>(r - w.top);
    out.pixels[2 * j + 1] = static_cast<int32_t>(c - w.left);
    if (in.labels.defined()) out.labels[j] = in.labels[i];
    if (in.raw_labels.defined()) out.raw_labels[j] = in.raw_labels[i];
    ++j;
  }
  return out;
}

}  // namespace comac::data
