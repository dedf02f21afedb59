#include "autograd/ops/concat.h"

#include "autograd/tape.h"
#include "kernels/concat.h"

namespace comac::ag {

namespace k = comac::kernels;

Var concat(const Var& a, const Var& b) {
  COMAC_CHECK(a.defined() && b.defined(), "concat: undefined input");
  const Shape& sa = a.shape();
  const Shape& sb = b.shape();
  bool ok = sa.ndim() == sb.ndim() && (sa.ndim() == 2 || sa.ndim() == 4) && sa[0] == sb[0];
  for (int d = 2; ok && d < sa.ndim(); ++d) ok = sa[d] == sb[d];
  COMAC_CHECK(ok, "concat: shapes ", sa.str(), " and ", sb.str(),
              " do not join along dimension 1 (expected [N, C1(, H, W)] and [N, C2(, H, W)])");
  Shape so = sa;
  so[1] = sa[1] + sb[1];
  const int64_t outer = sa[0], na = sa.inner(), nb = sb.inner();
  Tensor y = Tensor::empty(so);
  k::concat_forward(y.data(), a.value().data(), b.value().data(), outer, na, nb);
  return make_result("concat", std::move(y), needs_grad({&a, &b}), [a, b, outer, na, nb](Node* o) {
    k::concat_backward(a.requires_grad() ? a.grad_buffer().data() : nullptr,
                       b.requires_grad() ? b.grad_buffer().data() : nullptr, o->grad.data(), outer, na, nb);
  });
}

}  // namespace comac::ag
