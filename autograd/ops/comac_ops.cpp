#include "autograd/ops/comac_ops.h"

#include "autograd/tape.h"
#include "kernels/elementwise.h"
#include "kernels/normalize.h"

namespace comac::ag {

namespace k = comac::kernels;

Var l2_normalize(const Var& x) {
  COMAC_CHECK(x.dim() == 2, "l2_normalize: input shape ", x.shape().str(), ", expected [N, F]");
  const int64_t n = x.size(0), f = x.size(1);
  Tensor y = Tensor::empty({n, f}), norms = Tensor::empty({n});
  k::l2_normalize_forward(y.data(), norms.data(), x.value().data(), n, f);
  return make_result("l2_normalize", std::move(y), needs_grad({&x}), [x, norms, n, f](Node* out) {
    k::l2_normalize_backward(x.grad_buffer().data(), out->grad.data(), out->value.data(), norms.data(), n, f);
  });
}

Var class_contrastive(const Var& anchors, const IntTensor& cls, const Tensor& queues, int64_t classes,
                      const kernels::ContrastiveArgs& args) {
  COMAC_CHECK(anchors.dim() == 2, "class_contrastive: anchors shape ", anchors.shape().str(), ", expected [M, F]");
  const int64_t m = anchors.size(0), f = anchors.size(1);
  check_shape(cls, {m}, "class_contrastive anchor classes");
  COMAC_CHECK(queues.dim() == 2 && queues.size(1) == f && classes > 0 && queues.size(0) % classes == 0,
              "class_contrastive: queues shape ", queues.shape().str(), " for ", classes, " classes of ", f,
              " features");
  const int64_t nq = queues.size(0) / classes;
  const bool rg = needs_grad({&anchors});
  // The gradient is computed with the loss (one GEMM pass fewer than recomputing it) and
  // scaled by the incoming gradient in backward.
  Tensor da;
  if (rg) da = Tensor::zeros({m, f});
  Tensor loss = Tensor::empty({1});
  loss[0] = static_cast<float>(k::class_contrastive_forward_backward(rg ? da.data() : nullptr, 1.0f,
                                                                     anchors.value().data(), cls.data(),
                                                                     queues.data(), m, f, classes, nq, args));
  return make_result("class_contrastive", std::move(loss), rg, [anchors, da](Node* out) {
    k::axpy(anchors.grad_buffer().data(), out->grad[0], da.data(), da.numel());
  });
}

}  // namespace comac::ag
