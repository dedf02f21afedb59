#include "autograd/ops/conv.h"

#include "autograd/deferred_grads.h"
#include "autograd/tape.h"
#include "kernels/conv2d.h"
#include "kernels/conv_common.h"
#include "kernels/conv_transpose2d.h"

namespace comac::ag {

namespace k = comac::kernels;

namespace {
const float* data_or_null(const Var& v) { return v.defined() ? v.value().data() : nullptr; }
// The op name says the kernel family, so that a profile separates the 3x3 convs from the rest.
const char* conv2d_op_name(const k::Conv2dShape& s) {
  if (s.Kh == 3 && s.Kw == 3) return s.stride_h == 1 && s.stride_w == 1 ? "conv2d 3x3/1" : "conv2d 3x3/2";
  if (s.Kh == 1 && s.Kw == 1) return "conv2d 1x1";
  if (s.Kh == 7 && s.Kw == 7) return "conv2d 7x7";
  return "conv2d";
}
}  // namespace

Var conv2d(const Var& x, const Var& w, const Var& b, int64_t stride, int64_t pad) {
  COMAC_CHECK(x.defined() && w.defined(), "conv2d: undefined input or weight");
  COMAC_CHECK(x.dim() == 4 && w.dim() == 4, "conv2d: input ", x.shape().str(), " and weight ", w.shape().str(),
              " must be [N, Ci, H, W] and [Co, Ci, Kh, Kw]");
  COMAC_CHECK(x.size(1) == w.size(1), "conv2d: input ", x.shape().str(), " has ", x.size(1),
              " channels, weight ", w.shape().str(), " expects ", w.size(1));
  if (b.defined()) check_shape(b.value(), {w.size(0)}, "conv2d bias");
  const k::Conv2dShape s{.N = x.size(0), .Ci = x.size(1), .H = x.size(2), .W = x.size(3), .Co = w.size(0),
                         .Kh = w.size(2), .Kw = w.size(3), .stride_h = stride, .stride_w = stride,
                         .pad_h = pad, .pad_w = pad};
  k::conv2d_check(s);
  Tensor y = Tensor::empty({s.N, s.Co, s.Ho(), s.Wo()});
  k::conv2d_forward(y.data(), {.x = x.value().data()}, w.value().data(), data_or_null(b), s);
  return make_result(conv2d_op_name(s), std::move(y), needs_grad({&x, &w, &b}), [x, w, b, s](Node* out) {
    const k::ConvInput in{.x = x.value().data()};
    if (x.requires_grad())
      k::conv2d_backward_input({.x = x.grad_buffer().data()}, out->grad.data(), w.value().data(), in, s);
    float* db = b.requires_grad() ? b.grad_buffer().data() : nullptr;
    if (w.requires_grad()) {
      float* dw = w.grad_buffer().data();
      weight_grad(dw, [x, dw, db, dy = out->grad, s] {
        k::conv2d_backward_weight(dw, db, dy.data(), {.x = x.value().data()}, s);
      });
    } else if (db) {  // frozen weight, trainable bias
      k::add_channel_sums(db, out->grad.data(), s.N, s.Co, s.Ho() * s.Wo());
    }
  });
}

Var conv2d_concat(const Var& a, const Var& b, const Var& w, const Var& bias, int64_t stride, int64_t pad) {
  COMAC_CHECK(a.defined() && b.defined() && w.defined(), "conv2d_concat: undefined input or weight");
  COMAC_CHECK(a.dim() == 4 && b.dim() == 4 && w.dim() == 4, "conv2d_concat: inputs ", a.shape().str(), ", ",
              b.shape().str(), " and weight ", w.shape().str(), " must be [N, C, H, W] and [Co, Ci, Kh, Kw]");
  COMAC_CHECK(a.size(0) == b.size(0) && a.size(2) == b.size(2) && a.size(3) == b.size(3), "conv2d_concat: inputs ",
              a.shape().str(), " and ", b.shape().str(), " do not stack along the channels");
  COMAC_CHECK(a.size(1) + b.size(1) == w.size(1), "conv2d_concat: inputs ", a.shape().str(), " + ", b.shape().str(),
              " have ", a.size(1) + b.size(1), " channels, weight ", w.shape().str(), " expects ", w.size(1));
  if (bias.defined()) check_shape(bias.value(), {w.size(0)}, "conv2d_concat bias");
  const int64_t ca = a.size(1);
  const k::Conv2dShape s{.N = a.size(0), .Ci = ca + b.size(1), .H = a.size(2), .W = a.size(3), .Co = w.size(0),
                         .Kh = w.size(2), .Kw = w.size(3), .stride_h = stride, .stride_w = stride,
                         .pad_h = pad, .pad_w = pad};
  k::conv2d_check(s);
  Tensor y = Tensor::empty({s.N, s.Co, s.Ho(), s.Wo()});
  const k::ConvInput in{.x = b.value().data(), .head = a.value().data(), .head_channels = ca};
  k::conv2d_forward(y.data(), in, w.value().data(), data_or_null(bias), s);
  return make_result(conv2d_op_name(s), std::move(y), needs_grad({&a, &b, &w, &bias}),
                     [a, b, w, bias, s, in](Node* out) {
                       if (a.requires_grad() || b.requires_grad())
                         k::conv2d_backward_input({.x = b.requires_grad() ? b.grad_buffer().data() : nullptr,
                                                   .head = a.requires_grad() ? a.grad_buffer().data() : nullptr},
                                                  out->grad.data(), w.value().data(), in, s);
                       float* db = bias.requires_grad() ? bias.grad_buffer().data() : nullptr;
                       if (w.requires_grad()) {
                         float* dw = w.grad_buffer().data();
                         weight_grad(dw, [a, b, dw, db, dy = out->grad, in, s] {
                           k::conv2d_backward_weight(dw, db, dy.data(), in, s);
                         });
                       } else if (db) {
                         k::add_channel_sums(db, out->grad.data(), s.N, s.Co, s.Ho() * s.Wo());
                       }
                     });
}

Var conv_transpose2d(const Var& x, const Var& w, const Var& b) {
  COMAC_CHECK(x.defined() && w.defined(), "conv_transpose2d: undefined input or weight");
  COMAC_CHECK(x.dim() == 4 && w.dim() == 4 && w.size(2) == 2 && w.size(3) == 2, "conv_transpose2d: input ",
              x.shape().str(), " and weight ", w.shape().str(), " must be [N, Ci, H, W] and [Ci, Co, 2, 2]");
  COMAC_CHECK(x.size(1) == w.size(0), "conv_transpose2d: input ", x.shape().str(), " has ", x.size(1),
              " channels, weight ", w.shape().str(), " expects ", w.size(0));
  if (b.defined()) check_shape(b.value(), {w.size(1)}, "conv_transpose2d bias");
  const k::ConvTranspose2dShape s{.N = x.size(0), .Ci = x.size(1), .H = x.size(2), .W = x.size(3), .Co = w.size(1)};
  k::conv_transpose2d_check(s);
  Tensor y = Tensor::empty({s.N, s.Co, s.Ho(), s.Wo()});
  k::conv_transpose2d_forward(y.data(), x.value().data(), w.value().data(), data_or_null(b), s);
  return make_result("conv_transpose2d", std::move(y), needs_grad({&x, &w, &b}), [x, w, b, s](Node* out) {
    if (x.requires_grad())
      k::conv_transpose2d_backward_input(x.grad_buffer().data(), out->grad.data(), w.value().data(), s);
    float* db = b.requires_grad() ? b.grad_buffer().data() : nullptr;
    if (w.requires_grad()) {
      float* dw = w.grad_buffer().data();
      weight_grad(dw, [x, dw, db, dy = out->grad, s] {
        k::conv_transpose2d_backward_weight(dw, db, dy.data(), x.value().data(), s);
      });
    } else if (db) {
      k::add_channel_sums(db, out->grad.data(), s.N, s.Co, s.Ho() * s.Wo());
    }
  });
}

}  // namespace comac::ag
