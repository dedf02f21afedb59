#include "kernels/linear.h"

#include "kernels/gemm.h"
#include "tensor/work_counter.h"

namespace comac::kernels {

// As the convolutions: 2 FLOPs per multiply-add, the bias's adds not counted (PyTorch's
// FlopCounterMode neither).
void linear_forward(float* y, const float* x, const float* w, const float* b, int64_t n, int64_t in, int64_t out) {
  work::Count counted(work::contraction(n * in * out, work::kFloat * (n * in + in * out + (b ? out : 0) + n * out)));
  if (b) {
    for (int64_t i = 0; i < n; ++i)
      for (int64_t o = 0; o < out; ++o) y[i * out + o] = b[o];
  }
  gemm(y, x, w, {.M = n, .N = out, .K = in, .trans_b = true, .beta = b ? 1.0f : 0.0f});
}

void linear_backward_input(float* dx, const float* dy, const float* w, int64_t n, int64_t in, int64_t out) {
  work::Count counted(work::contraction(n * in * out, work::kFloat * (n * out + in * out + 2 * n * in)));
  gemm(dx, dy, w, {.M = n, .N = in, .K = out, .beta = 1.0f});
}

void linear_backward_params(float* dw, float* db, const float* dy, const float* x, int64_t n, int64_t in,
                            int64_t out) {
  work::Count counted(work::contraction(dw ? n * in * out : 0,
                                       work::kFloat * (n * out + (dw ? n * in + 2 * in * out : 0) + (db ? 2 * out : 0))));
  if (dw) gemm(dw, dy, x, {.M = out, .N = in, .K = n, .trans_a = true, .beta = 1.0f});
  if (db) {
    for (int64_t i = 0; i < n; ++i)
      for (int64_t o = 0; o < out; ++o) db[o] += dy[i * out + o];
  }
}

void linear_forward_reference(float* y, const float* x, const float* w, const float* b, int64_t n, int64_t in,
                              int64_t out) {
  for (int64_t i = 0; i < n; ++i)
    for (int64_t o = 0; o < out; ++o) {
      double acc = b ? b[o] : 0.0;
      for (int64_t k = 0; k < in; ++k) acc += static_cast<double>(x[i * in + k]) * w[o * in + k];
      y[i * out + o] = static_cast<float>(acc);
    }
}

}  // namespace comac::kernels
