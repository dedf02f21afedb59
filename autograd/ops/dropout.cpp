#include "autograd/ops/dropout.h"

#include "autograd/tape.h"
#include "kernels/dropout.h"

namespace comac::ag {

namespace k = comac::kernels;

Var dropout(const Var& x, float p, Rng& rng, bool training) {
  COMAC_CHECK(p >= 0.0f && p <= 1.0f, "dropout: probability ", p, " outside [0, 1] for input ", x.shape().str());
  if (!training || p == 0.0f) return x;
  Tensor y = Tensor::empty(x.shape()), mask = Tensor::empty(x.shape());
  k::dropout_forward(y.data(), mask.data(), x.value().data(), y.numel(), p, rng.next_u64());
  return make_result("dropout", std::move(y), needs_grad({&x}), [x, mask](Node* o) {
    k::dropout_backward(x.grad_buffer().data(), o->grad.data(), mask.data(), mask.numel());
  });
}

}  // namespace comac::ag
