#include "autograd/ops/resize.h"

#include "autograd/tape.h"
#include "kernels/resize.h"

namespace comac::ag {

namespace k = comac::kernels;

namespace {
k::ResizeDims dims_of(const Shape& s, int64_t out_h, int64_t out_w, const char* op) {
  COMAC_CHECK(s.ndim() == 4, op, ": input shape ", s.str(), ", expected [N, C, H, W]");
  COMAC_CHECK(out_h >= 1 && out_w >= 1, op, ": output size ", out_h, "x", out_w, " for input ", s.str(),
              " must be positive");
  return {.planes = s[0] * s[1], .in_h = s[2], .in_w = s[3], .out_h = out_h, .out_w = out_w};
}

template <class Fwd, class Bwd>
Var resize_op(const char* op, const Var& x, int64_t out_h, int64_t out_w, Fwd fwd, Bwd bwd) {
  const k::ResizeDims d = dims_of(x.shape(), out_h, out_w, op);
  Tensor y = Tensor::empty({x.size(0), x.size(1), out_h, out_w});
  fwd(y.data(), x.value().data(), d);
  return make_result(op, std::move(y), needs_grad({&x}),
                     [x, d, bwd](Node* o) { bwd(x.grad_buffer().data(), o->grad.data(), d); });
}
}  // namespace

Var resize_nearest(const Var& x, int64_t out_h, int64_t out_w) {
  return resize_op("resize_nearest", x, out_h, out_w, k::resize_nearest_forward, k::resize_nearest_backward);
}

Var upsample_nearest(const Var& x, int64_t factor) {
  COMAC_CHECK(factor >= 1, "upsample_nearest: factor ", factor, " for input ", x.shape().str(), " must be >= 1");
  COMAC_CHECK(x.dim() == 4, "upsample_nearest: input shape ", x.shape().str(), ", expected [N, C, H, W]");
  return resize_nearest(x, x.size(2) * factor, x.size(3) * factor);
}

Var resize_bilinear(const Var& x, int64_t out_h, int64_t out_w) {
  return resize_op("resize_bilinear", x, out_h, out_w, k::resize_bilinear_forward, k::resize_bilinear_backward);
}

Tensor resize_image_bilinear(const Tensor& image, int64_t out_h, int64_t out_w) {
  COMAC_CHECK(image.dim() == 3 || image.dim() == 4, "resize_image_bilinear: image shape ", image.shape().str(),
              ", expected [C, H, W] or [N, C, H, W]");
  const bool chw = image.dim() == 3;
  const Shape s4 = chw ? Shape{1, image.size(0), image.size(1), image.size(2)} : image.shape();
  const k::ResizeDims d = dims_of(s4, out_h, out_w, "resize_image_bilinear");
  Tensor y = chw ? Tensor::empty({s4[1], out_h, out_w}) : Tensor::empty({s4[0], s4[1], out_h, out_w});
  k::resize_bilinear_forward(y.data(), image.data(), d);
  return y;
}

Tensor resize_image_bilinear(const Tensor& image, double s) {
  COMAC_CHECK(image.dim() == 3 || image.dim() == 4, "resize_image_bilinear: image shape ", image.shape().str(),
              ", expected [C, H, W] or [N, C, H, W]");
  const int64_t H = image.size(image.dim() - 2), W = image.size(image.dim() - 1);
  return resize_image_bilinear(image, k::resized_size(H, s), k::resized_size(W, s));
}

}  // namespace comac::ag
