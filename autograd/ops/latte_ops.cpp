#include "autograd/ops/latte_ops.h"

#include "autograd/tape.h"
#include "kernels/latte/voxel_kl.h"

namespace comac::ag {

Var voxel_consistency(const Var& probs, const IntTensor& start, const IntTensor& points, const Tensor& q,
                      const Tensor& w) {
  COMAC_CHECK(probs.dim() == 2, "voxel_consistency: probs shape ", probs.shape().str(), ", expected [n, K]");
  const int64_t K = probs.size(1);
  const int64_t V = w.numel();
  check_shape(start, {V + 1}, "voxel_consistency voxel starts");
  check_shape(q, {V, K}, "voxel_consistency targets");
  COMAC_CHECK(points.numel() == (V > 0 ? start[V] : 0), "voxel_consistency: ", points.numel(), " point indices for ",
              V > 0 ? start[V] : 0, " voxel rows");
  for (int64_t j = 0; j < points.numel(); ++j)
    COMAC_CHECK(points[j] >= 0 && points[j] < probs.size(0), "voxel_consistency: row ", points[j], " of ",
                probs.size(0));
  Tensor s = Tensor::empty({V, K});
  Tensor loss = Tensor::empty({1});
  loss[0] = static_cast<float>(kernels::voxel_kl_forward(s.data(), probs.value().data(), start.data(), points.data(),
                                                         q.data(), w.data(), V, K));
  return make_result("voxel_consistency", std::move(loss), needs_grad({&probs}),
                     [probs, s, start, points, q, w, V, K](Node* out) {
                       kernels::voxel_kl_backward(probs.grad_buffer().data(), out->grad[0], s.data(), start.data(),
                                                  points.data(), q.data(), w.data(), V, K);
                     });
}

}  // namespace comac::ag
