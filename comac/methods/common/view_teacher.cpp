#include "comac/methods/common/view_teacher.h"

#include "autograd/tape.h"
#include "comac/methods/common/views.h"
#include "kernels/elementwise.h"

namespace comac::methods {

models::NetOutput view_forward(const models::SourceModel& model, int m, int v, const data::Frame& f,
                               const ViewSet& views) {
  ag::NoGradGuard ng;
  COMAC_CHECK(v >= -1 && v < views.count(m), "view_forward: view ", v, " of ", views.count(m), " (modality ", m, ")");
  if (m == k2D) {
    if (v < 0) return model.net2d->forward(f.image, f.pixels);
    ImageView iv = resized_view(f.image, f.pixels, views.resize[v]);
    return model.net2d->forward(iv.image, iv.pixels);
  }
  return model.net3d->forward(v < 0 ? f.points : rotated_points(f.points, views.rotate[v]));
}

void ViewMean::add(const Tensor& x) {
  if (!sum_.defined()) sum_ = Tensor::zeros(x.shape());
  check_shape(x, sum_.shape(), "ViewMean::add");
  kernels::axpy(sum_.data(), 1.0f, x.data(), x.numel());
  ++n_;
}

Tensor ViewMean::mean() {
  COMAC_CHECK(n_ > 0, "ViewMean::mean of no views");
  kernels::scale_forward(sum_.data(), sum_.data(), 1.0f / static_cast<float>(n_), sum_.numel());
  Tensor out = sum_;
  sum_ = Tensor();
  n_ = 0;
  return out;
}

}  // namespace comac::methods
