#include "autograd/ops/gather.h"

#include "autograd/tape.h"
#include "kernels/gather.h"

namespace comac::ag {

namespace k = comac::kernels;

Var gather_pixels(const Var& x, const IntTensor& pixels) {
  COMAC_CHECK(x.defined() && x.dim() == 4 && x.size(0) == 1, "gather_pixels: feature map shape ",
              x.defined() ? x.shape().str() : std::string("undefined"), ", expected [1, C, H, W]");
  COMAC_CHECK(pixels.defined() && pixels.dim() == 2 && pixels.size(1) == 2, "gather_pixels: pixels shape ",
              pixels.defined() ? pixels.shape().str() : std::string("undefined"), ", expected [M, 2] (row, col)");
  const int64_t C = x.size(1), H = x.size(2), W = x.size(3), M = pixels.size(0);
  Tensor y = Tensor::empty({M, C});
  k::gather_pixels_forward(y.data(), x.value().data(), pixels.data(), M, C, H, W);  // checks the pixels
  return make_result("gather_pixels", std::move(y), needs_grad({&x}), [x, pixels, M, C, H, W](Node* o) {
    k::gather_pixels_backward(x.grad_buffer().data(), o->grad.data(), pixels.data(), M, C, H, W);
  });
}

Var nchw_to_rows(const Var& x) {
  COMAC_CHECK(x.defined() && x.dim() == 4, "nchw_to_rows: input shape ",
              x.defined() ? x.shape().str() : std::string("undefined"), ", expected [N, C, H, W]");
  const int64_t N = x.size(0), C = x.size(1), HW = x.size(2) * x.size(3);
  Tensor y = Tensor::empty({N * HW, C});
  k::nchw_to_rows_forward(y.data(), x.value().data(), N, C, HW);
  return make_result("nchw_to_rows", std::move(y), needs_grad({&x}), [x, N, C, HW](Node* o) {
    k::nchw_to_rows_backward(x.grad_buffer().data(), o->grad.data(), N, C, HW);
  });
}

}  // namespace comac::ag
