#include "autograd/ops/softmax.h"

#include "autograd/ops/basic.h"
#include "autograd/tape.h"

namespace comac::ag {

namespace k = comac::kernels;

namespace {
void check_logits(const Var& z, const char* op) {
  COMAC_CHECK(z.defined() && z.dim() == 2 && z.size(1) >= 1, op, ": logits shape ",
              z.defined() ? z.shape().str() : std::string("undefined"), ", expected [N, C] with C >= 1");
}
void check_target(const Tensor& t, const Var& z, const char* op) {
  COMAC_CHECK(t.defined() && t.shape() == z.shape(), op, ": target shape ",
              t.defined() ? t.shape().str() : std::string("undefined"), " differs from logits ", z.shape().str());
}
// Mean over rows; an empty batch gives a constant 0 rather than 0 / 0.
Var mean_rows(const Var& rows) {
  if (rows.numel() == 0) return Var(Tensor::zeros({1}));
  return mean(rows);
}

// A per-row loss against a detached target [N, C] (the kernels' shared signature).
using RowForward = void (*)(float*, float*, const float*, const float*, int64_t, int64_t);
using RowBackward = void (*)(float*, const float*, const float*, const float*, const float*, int64_t, int64_t);
Var targeted_row_loss(const char* op, const Var& z, const Tensor& target, RowForward fwd, RowBackward bwd) {
  check_logits(z, op);
  check_target(target, z, op);
  const int64_t N = z.size(0), C = z.size(1);
  Tensor out = Tensor::empty({N}), stats = Tensor::empty({N, 2});
  fwd(out.data(), stats.data(), z.value().data(), target.data(), N, C);
  return make_result(op, std::move(out), needs_grad({&z}), [z, target, stats, N, C, bwd](Node* o) {
    bwd(z.grad_buffer().data(), o->grad.data(), z.value().data(), stats.data(), target.data(), N, C);
  });
}
}  // namespace

Var softmax(const Var& z) {
  check_logits(z, "softmax");
  const int64_t N = z.size(0), C = z.size(1);
  Tensor p = Tensor::empty(z.shape());
  k::softmax_forward(p.data(), z.value().data(), N, C);
  return make_result("softmax", std::move(p), needs_grad({&z}), [z, N, C](Node* o) {
    k::softmax_backward(z.grad_buffer().data(), o->value.data(), o->grad.data(), N, C);
  });
}

Tensor softmax_probabilities(const Tensor& z) {
  COMAC_CHECK(z.defined() && z.dim() == 2 && z.size(1) >= 1, "softmax_probabilities: logits shape ",
              z.defined() ? z.shape().str() : std::string("undefined"), ", expected [N, C] with C >= 1");
  Tensor p = Tensor::empty(z.shape());
  k::softmax_forward_double_sum(p.data(), z.data(), z.size(0), z.size(1));
  return p;
}

Var log_softmax(const Var& z) {
  check_logits(z, "log_softmax");
  const int64_t N = z.size(0), C = z.size(1);
  Tensor ls = Tensor::empty(z.shape());
  k::log_softmax_forward(ls.data(), z.value().data(), N, C);
  return make_result("log_softmax", std::move(ls), needs_grad({&z}), [z, N, C](Node* o) {
    k::log_softmax_backward(z.grad_buffer().data(), o->value.data(), o->grad.data(), N, C);
  });
}

Var cross_entropy(const Var& z, const IntTensor& labels, const Tensor& weights, int32_t ignore_index) {
  check_logits(z, "cross_entropy");
  const int64_t N = z.size(0), C = z.size(1);
  COMAC_CHECK(labels.defined() && labels.dim() == 1 && labels.numel() == N, "cross_entropy: labels shape ",
              labels.defined() ? labels.shape().str() : std::string("undefined"), " for logits ",
              z.shape().str(), ", expected [", N, "]");
  if (weights.defined()) check_shape(weights, {C}, "cross_entropy class weights");
  Tensor loss = Tensor::empty({1}), stats = Tensor::empty({N, 2});
  double total_weight = 0.0;
  const float* w = weights.defined() ? weights.data() : nullptr;
  k::cross_entropy_forward(loss.data(), stats.data(), &total_weight, z.value().data(), labels.data(), w, N, C,
                           ignore_index);
  return make_result("cross_entropy", std::move(loss), needs_grad({&z}),
                     [z, labels, weights, stats, total_weight, N, C, ignore_index](Node* o) {
                       k::cross_entropy_backward(z.grad_buffer().data(), o->grad[0], z.value().data(),
                                                 stats.data(), labels.data(),
                                                 weights.defined() ? weights.data() : nullptr, total_weight, N, C,
                                                 ignore_index);
                     });
}

Var soft_cross_entropy_rows(const Var& z, const Tensor& q) {
  return targeted_row_loss("soft_cross_entropy", z, q, k::soft_cross_entropy_forward, k::soft_cross_entropy_backward);
}
Var soft_cross_entropy(const Var& z, const Tensor& q) { return mean_rows(soft_cross_entropy_rows(z, q)); }

Var entropy(const Var& z) {
  check_logits(z, "entropy");
  const int64_t N = z.size(0), C = z.size(1);
  Tensor h = Tensor::empty({N}), stats = Tensor::empty({N, 2});
  k::entropy_forward(h.data(), stats.data(), z.value().data(), N, C);
  return make_result("entropy", std::move(h), needs_grad({&z}), [z, stats, N, C](Node* o) {
    k::entropy_backward(z.grad_buffer().data(), o->grad.data(), z.value().data(), stats.data(), o->value.data(), N,
                        C);
  });
}
Var entropy_mean(const Var& z) { return mean_rows(entropy(z)); }

Var kl_div_rows(const Tensor& p, const Var& z) {
  return targeted_row_loss("kl_div", z, p, k::kl_div_forward, k::kl_div_backward);
}
Var kl_div(const Tensor& p, const Var& z) { return mean_rows(kl_div_rows(p, z)); }

}  // namespace comac::ag
