#include "autograd/ops/conv_bn_relu.h"

#include <cmath>

#include "autograd/ops/norm_stats.h"
#include "autograd/deferred_grads.h"
#include "autograd/tape.h"
#include "kernels/bn_relu.h"
#include "kernels/conv2d.h"
#include "kernels/conv_common.h"

namespace comac::ag {

namespace k = comac::kernels;

namespace {
const float* data_or_null(const Var& v) { return v.defined() ? v.value().data() : nullptr; }
float* grad_or_null(const Var& v) { return v.defined() && v.requires_grad() ? v.grad_buffer().data() : nullptr; }
// The checks both ops share, and the batch norm's statistics as batch_norm_relu computes them
// (scale/shift: the conv's input pre-op).
struct BnInput {
  Tensor mean, invstd, scale, shift;
  k::BnDims d;
  bool batch_stats = false;
  int64_t ca = 0;
};
BnInput bn_input(const char* where, const Var& skip, const Var& x, const Var& gamma, const Var& beta,
                 Tensor& running_mean, Tensor& running_var, const BatchNormArgs& args, const Var& w, const Var& bias) {
  COMAC_CHECK(x.defined() && w.defined(), where, ": undefined input or weight");
  COMAC_CHECK(x.dim() == 4 && w.dim() == 4, where, ": input ", x.shape().str(), " and weight ", w.shape().str(),
              " must be [N, C, H, W] and [Co, Ci, Kh, Kw]");
  BnInput b;
  const int64_t C = x.size(1);
  b.ca = skip.defined() ? skip.size(1) : 0;
  if (skip.defined())
    COMAC_CHECK(skip.dim() == 4 && skip.size(0) == x.size(0) && skip.size(2) == x.size(2) && skip.size(3) == x.size(3),
                where, ": skip ", skip.shape().str(), " and input ", x.shape().str(), " do not stack along the channels");
  COMAC_CHECK(b.ca + C == w.size(1), where, ": ", b.ca, " skip + ", C, " input channels, weight ", w.shape().str(),
              " expects ", w.size(1));
  if (gamma.defined()) check_shape(gamma.value(), {C}, "conv2d_bn_relu_input gamma");
  if (beta.defined()) check_shape(beta.value(), {C}, "conv2d_bn_relu_input beta");
  if (bias.defined()) check_shape(bias.value(), {w.size(0)}, "conv2d_bn_relu_input bias");
  check_shape(running_mean, {C}, "conv2d_bn_relu_input running_mean");
  check_shape(running_var, {C}, "conv2d_bn_relu_input running_var");
  b.d = k::BnDims{.outer = x.size(0), .channels = C, .inner = x.size(2) * x.size(3)};
  b.batch_stats = normalises_with_batch(args.mode);
  b.mean = Tensor::empty({C}), b.invstd = Tensor::empty({C}), b.scale = Tensor::empty({C}), b.shift = Tensor::empty({C});
  norm_mean_invstd(b.mean, b.invstd, running_mean, running_var, args, b.d, x.shape(), where,
                   [&](float* m, float* v) { k::bn_relu_stats(m, v, x.value().data(), b.d); });
  k::bn_relu_scale_shift(b.scale.data(), b.shift.data(), b.mean.data(), b.invstd.data(), data_or_null(gamma),
                         data_or_null(beta), C);
  return b;
}
// da (the gradient with respect to relu(batch_norm(x)), x's shape) through the batch norm.
// When x has no gradient yet (its only consumer is the conv), da becomes x's gradient in
// place: one full-size buffer fewer at the training step's peak.
void bn_input_backward(Tensor& da, const Var& x, const Var& gamma, const Var& beta, const BnInput& b) {
  const bool in_place = x.requires_grad() && !x.grad().defined();
  k::bn_relu_backward_recompute(in_place ? da.data() : grad_or_null(x), grad_or_null(gamma), grad_or_null(beta), da.data(),
                                x.value().data(), b.mean.data(), b.invstd.data(), data_or_null(gamma), b.scale.data(),
                                b.shift.data(), b.d, b.batch_stats);
  if (in_place) x.grad() = da;
}

// The conv of [skip; relu(bn(x))] through the kernels' input descriptor, over the whole map or
// (pixels given) at those pixels only; the backward as both ops share it.
Var conv_of_bn_input(const char* name, const Var& skip, const Var& x, const Var& gamma, const Var& beta,
                     const BnInput& bi, const Var& w, const Var& bias, const k::Conv2dShape& s,
                     const IntTensor* pixels) {
  const IntTensor px = pixels ? *pixels : IntTensor();  // kept alive by the backward's copy
  k::ConvInput in{.x = x.value().data(), .head = data_or_null(skip), .head_channels = bi.ca,
                  .preop = k::BnReluPreop{bi.scale.data(), bi.shift.data()}};
  if (pixels) in.pixels = k::ConvPixels{px.data(), px.size(0)};
  Tensor y = pixels ? Tensor::empty({px.size(0), s.Co}) : Tensor::empty({s.N, s.Co, s.Ho(), s.Wo()});
  k::conv2d_forward(y.data(), in, w.value().data(), data_or_null(bias), s);
  return make_result(
      name, std::move(y), needs_grad({&skip, &x, &gamma, &beta, &w, &bias}),
      [skip, x, gamma, beta, w, bias, bi, s, px, in](Node* out) {
        const float* dy = out->grad.data();
        float* db = grad_or_null(bias);
        if (w.requires_grad()) {
          float* dw = w.grad_buffer().data();
          // the task owns what `in` points into: skip, x, the pre-op's scale and shift, px
          weight_grad(dw, [skip, x, bi, px, in, s, dw, db, g = out->grad] {
            k::conv2d_backward_weight(dw, db, g.data(), in, s);
          });
        } else if (db && in.pixels)  // frozen weight, trainable bias
          for (int64_t m = 0; m < px.size(0); ++m)
            for (int64_t co = 0; co < s.Co; ++co) db[co] += dy[m * s.Co + co];
        else if (db)
          k::add_channel_sums(db, dy, s.N, s.Co, s.Ho() * s.Wo());
        const bool need_x = x.requires_grad() || gamma.requires_grad() || beta.requires_grad();
        float* dskip = grad_or_null(skip);
        if (!need_x && !dskip) return;
        Tensor da = need_x ? Tensor::zeros(x.shape()) : Tensor();
        k::conv2d_backward_input({.x = need_x ? da.data() : nullptr, .head = dskip}, dy, w.value().data(), in, s);
        if (need_x) bn_input_backward(da, x, gamma, beta, bi);
      });
}
}  // namespace

Var conv2d_bn_relu_input(const Var& skip, const Var& x, const Var& gamma, const Var& beta, Tensor& running_mean,
                         Tensor& running_var, const BatchNormArgs& args, const Var& w, const Var& bias, int64_t stride,
                         int64_t pad) {
  const BnInput bi = bn_input("conv2d_bn_relu_input", skip, x, gamma, beta, running_mean, running_var, args, w, bias);
  const k::Conv2dShape s{.N = x.size(0), .Ci = w.size(1), .H = x.size(2), .W = x.size(3), .Co = w.size(0),
                         .Kh = w.size(2), .Kw = w.size(3), .stride_h = stride, .stride_w = stride,
                         .pad_h = pad, .pad_w = pad};
  k::conv2d_check(s);
  return conv_of_bn_input("conv2d+bn_relu_input", skip, x, gamma, beta, bi, w, bias, s, nullptr);
}

Var conv2d_bn_relu_input_at(const Var& skip, const Var& x, const Var& gamma, const Var& beta, Tensor& running_mean,
                            Tensor& running_var, const BatchNormArgs& args, const Var& w, const Var& bias,
                            const IntTensor& pixels, int64_t pad) {
  const BnInput bi =
      bn_input("conv2d_bn_relu_input_at", skip, x, gamma, beta, running_mean, running_var, args, w, bias);
  COMAC_CHECK(x.size(0) == 1, "conv2d_bn_relu_input_at: one image, got ", x.shape().str());
  check_ndim(pixels, 2, "conv2d_bn_relu_input_at pixels");
  COMAC_CHECK(pixels.size(1) == 2, "conv2d_bn_relu_input_at: pixels ", pixels.shape().str(), ", expected [M, 2]");
  const k::Conv2dShape s{.N = 1, .Ci = w.size(1), .H = x.size(2), .W = x.size(3), .Co = w.size(0), .Kh = w.size(2),
                         .Kw = w.size(3), .pad_h = pad, .pad_w = pad};
  return conv_of_bn_input("conv2d_at+bn_relu_input", skip, x, gamma, beta, bi, w, bias, s, &pixels);
}

}  // namespace comac::ag
