#include "autograd/ops/pool.h"

#include "autograd/tape.h"
#include "kernels/pool.h"

namespace comac::ag {

namespace k = comac::kernels;

Var max_pool2d(const Var& x, const MaxPoolArgs& a) {
  COMAC_CHECK(x.defined() && x.dim() == 4, "max_pool2d: input shape ",
              x.defined() ? x.shape().str() : std::string("undefined"), ", expected [N, C, H, W]");
  const k::PoolDims d{.N = x.size(0), .C = x.size(1), .H = x.size(2), .W = x.size(3), .kh = a.kh, .kw = a.kw,
                      .sh = a.sh, .sw = a.sw, .ph = a.ph, .pw = a.pw};
  k::check_pool_dims(d);
  const Shape out{d.N, d.C, d.out_h(), d.out_w()};
  Tensor y = Tensor::empty(out);
  const bool rg = needs_grad({&x});
  IntTensor argmax = rg ? IntTensor::empty(out) : IntTensor();  // no indices without a backward
  k::max_pool2d_forward(y.data(), rg ? argmax.data() : nullptr, x.value().data(), d);
  return make_result("max_pool2d", std::move(y), rg, [x, argmax, d](Node* o) {
    k::max_pool2d_backward(x.grad_buffer().data(), o->grad.data(), argmax.data(), d);
  });
}

}  // namespace comac::ag
