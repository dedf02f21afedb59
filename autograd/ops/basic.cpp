#include "autograd/ops/basic.h"

#include "autograd/tape.h"
#include "kernels/elementwise.h"
#include "kernels/gemm.h"
#include "kernels/linear.h"

namespace comac::ag {

namespace k = comac::kernels;

namespace {
void check_same(const Var& a, const Var& b, const char* op) {
  COMAC_CHECK(a.defined() && b.defined(), op, ": undefined input");
  COMAC_CHECK(a.shape() == b.shape(), op, ": shapes ", a.shape().str(), " and ", b.shape().str(), " differ");
}
}  // namespace

Var add(const Var& a, const Var& b) { return add_scaled(a, b, 1.0f); }
Var sub(const Var& a, const Var& b) { return add_scaled(a, b, -1.0f); }

Var add_scaled(const Var& a, const Var& b, float s) {
  check_same(a, b, "add");
  Tensor y = Tensor::empty(a.shape());
  const int64_t n = y.numel();
  for (int64_t i = 0; i < n; ++i) y[i] = a.value()[i] + s * b.value()[i];
  return make_result("add", std::move(y), needs_grad({&a, &b}), [a, b, s](Node* out) {
    const int64_t n = out->grad.numel();
    if (a.requires_grad()) k::axpy(a.grad_buffer().data(), 1.0f, out->grad.data(), n);
    if (b.requires_grad()) k::axpy(b.grad_buffer().data(), s, out->grad.data(), n);
  });
}

Var mul(const Var& a, const Var& b) {
  check_same(a, b, "mul");
  Tensor y = Tensor::empty(a.shape());
  k::mul_forward(y.data(), a.value().data(), b.value().data(), y.numel());
  return make_result("mul", std::move(y), needs_grad({&a, &b}), [a, b](Node* out) {
    const int64_t n = out->grad.numel();
    if (a.requires_grad()) k::mul_accumulate(a.grad_buffer().data(), out->grad.data(), b.value().data(), n);
    if (b.requires_grad()) k::mul_accumulate(b.grad_buffer().data(), out->grad.data(), a.value().data(), n);
  });
}

Var scale(const Var& a, float s) {
  Tensor y = Tensor::empty(a.shape());
  k::scale_forward(y.data(), a.value().data(), s, y.numel());
  return make_result("scale", std::move(y), needs_grad({&a}), [a, s](Node* out) {
    k::axpy(a.grad_buffer().data(), s, out->grad.data(), out->grad.numel());
  });
}

Var sum(const Var& a) {
  Tensor y = Tensor::empty({1});
  y[0] = static_cast<float>(k::sum(a.value().data(), a.numel()));
  return make_result("sum", std::move(y), needs_grad({&a}), [a](Node* out) {
    const float g = out->grad[0];
    Tensor& ga = a.grad_buffer();
    for (int64_t i = 0, n = ga.numel(); i < n; ++i) ga[i] += g;
  });
}

Var mean(const Var& a) {
  COMAC_CHECK(a.numel() > 0, "mean of an empty tensor ", a.shape().str());
  Tensor y = Tensor::empty({1});
  const float inv = 1.0f / static_cast<float>(a.numel());
  y[0] = static_cast<float>(k::sum(a.value().data(), a.numel()) / static_cast<double>(a.numel()));
  return make_result("mean", std::move(y), needs_grad({&a}), [a, inv](Node* out) {
    const float g = out->grad[0] * inv;
    Tensor& ga = a.grad_buffer();
    for (int64_t i = 0, n = ga.numel(); i < n; ++i) ga[i] += g;
  });
}

Var linear(const Var& x, const Var& w, const Var& b) {
  COMAC_CHECK(w.dim() == 2, "linear: weight shape ", w.shape().str(), ", expected [out, in]");
  const int64_t out_f = w.size(0), in_f = w.size(1);
  COMAC_CHECK(x.dim() >= 1 && x.size(x.dim() - 1) == in_f, "linear: input shape ", x.shape().str(),
              " does not end in ", in_f, " features (weight ", w.shape().str(), ")");
  if (b.defined()) check_shape(b.value(), {out_f}, "linear bias");
  const int64_t n = x.numel() / in_f;
  Tensor y = Tensor::empty({n, out_f});
  k::linear_forward(y.data(), x.value().data(), w.value().data(), b.defined() ? b.value().data() : nullptr, n,
                    in_f, out_f);
  return make_result("linear", std::move(y), needs_grad({&x, &w, &b}),
                     [x, w, b, n, in_f, out_f](Node* out) {
                       const float* dy = out->grad.data();
                       if (x.requires_grad())
                         k::linear_backward_input(x.grad_buffer().data(), dy, w.value().data(), n, in_f, out_f);
                       float* dw = w.requires_grad() ? w.grad_buffer().data() : nullptr;
                       float* db = b.requires_grad() ? b.grad_buffer().data() : nullptr;
                       k::linear_backward_params(dw, db, dy, x.value().data(), n, in_f, out_f);
                     });
}

Var matmul(const Var& a, const Var& b) {
  COMAC_CHECK(a.dim() == 2 && b.dim() == 2 && a.size(1) == b.size(0), "matmul: shapes ", a.shape().str(),
              " and ", b.shape().str(), " do not chain");
  const int64_t M = a.size(0), K = a.size(1), N = b.size(1);
  Tensor y = Tensor::empty({M, N});
  k::gemm(y.data(), a.value().data(), b.value().data(), {.M = M, .N = N, .K = K});
  return make_result("matmul", std::move(y), needs_grad({&a, &b}), [a, b, M, N, K](Node* out) {
    const float* dy = out->grad.data();
    if (a.requires_grad())  // da += dy * b^T
      k::gemm(a.grad_buffer().data(), dy, b.value().data(), {.M = M, .N = K, .K = N, .trans_b = true, .beta = 1});
    if (b.requires_grad())  // db += a^T * dy
      k::gemm(b.grad_buffer().data(), a.value().data(), dy, {.M = K, .N = N, .K = M, .trans_a = true, .beta = 1});
  });
}

Var gather_rows(const Var& x, const IntTensor& index) {
  COMAC_CHECK(x.dim() == 2, "gather_rows: input shape ", x.shape().str(), ", expected [N, C]");
  const int64_t rows = x.size(0), C = x.size(1), M = index.numel();
  for (int64_t i = 0; i < M; ++i)
    COMAC_CHECK(index[i] >= -1 && index[i] < rows, "gather_rows: index[", i, "] = ", index[i], " outside [0, ",
                rows, ")");
  Tensor y = Tensor::empty({M, C});
  for (int64_t i = 0; i < M; ++i) {
    float* dst = y.data() + i * C;
    if (index[i] < 0) {
      for (int64_t c = 0; c < C; ++c) dst[c] = 0.0f;
    } else {
      const float* src = x.value().data() + index[i] * C;
      for (int64_t c = 0; c < C; ++c) dst[c] = src[c];
    }
  }
  return make_result("gather_rows", std::move(y), needs_grad({&x}), [x, index, M, C](Node* out) {
    float* gx = x.grad_buffer().data();
    const float* gy = out->grad.data();
    for (int64_t i = 0; i < M; ++i) {
      if (index[i] < 0) continue;
      float* dst = gx + index[i] * C;
      for (int64_t c = 0; c < C; ++c) dst[c] += gy[i * C + c];
    }
  });
}

}  // namespace comac::ag
