#include "autograd/ops/conv_bn_relu.h"

#include <cmath>

#include "autograd/ops/norm_stats.h"
#include "autograd/tape.h"
#include "kernels/bn_relu.h"
#include "kernels/conv2d_cat.h"
#include "kernels/conv_common.h"

namespace comac::ag {

namespace k = comac::kernels;

namespace {
const float* data_or_null(const Var& v) { return v.defined() ? v.value().data() : nullptr; }
float* grad_or_null(const Var& v) { return v.defined() && v.requires_grad() ? v.grad_buffer().data() : nullptr; }
}  // namespace

Var conv2d_bn_relu_input(const Var& skip, const Var& x, const Var& gamma, const Var& beta, Tensor& running_mean,
                         Tensor& running_var, const BatchNormArgs& args, const Var& w, const Var& bias, int64_t stride,
                         int64_t pad) {
  COMAC_CHECK(x.defined() && w.defined(), "conv2d_bn_relu_input: undefined input or weight");
  COMAC_CHECK(x.dim() == 4 && w.dim() == 4, "conv2d_bn_relu_input: input ", x.shape().str(), " and weight ",
              w.shape().str(), " must be [N, C, H, W] and [Co, Ci, Kh, Kw]");
  const int64_t C = x.size(1), ca = skip.defined() ? skip.size(1) : 0;
  if (skip.defined())
    COMAC_CHECK(skip.dim() == 4 && skip.size(0) == x.size(0) && skip.size(2) == x.size(2) && skip.size(3) == x.size(3),
                "conv2d_bn_relu_input: skip ", skip.shape().str(), " and input ", x.shape().str(),
                " do not stack along the channels");
  COMAC_CHECK(ca + C == w.size(1), "conv2d_bn_relu_input: ", ca, " skip + ", C, " input channels, weight ",
              w.shape().str(), " expects ", w.size(1));
  if (gamma.defined()) check_shape(gamma.value(), {C}, "conv2d_bn_relu_input gamma");
  if (beta.defined()) check_shape(beta.value(), {C}, "conv2d_bn_relu_input beta");
  if (bias.defined()) check_shape(bias.value(), {w.size(0)}, "conv2d_bn_relu_input bias");
  check_shape(running_mean, {C}, "conv2d_bn_relu_input running_mean");
  check_shape(running_var, {C}, "conv2d_bn_relu_input running_var");
  const k::BnDims d{.outer = x.size(0), .channels = C, .inner = x.size(2) * x.size(3)};
  const k::Conv2dShape s{.N = x.size(0), .Ci = ca + C, .H = x.size(2), .W = x.size(3), .Co = w.size(0),
                         .Kh = w.size(2), .Kw = w.size(3), .stride_h = stride, .stride_w = stride,
                         .pad_h = pad, .pad_w = pad};
  k::conv2d_check(s);
  // The batch norm's statistics, as batch_norm_relu computes them.
  const bool batch_stats = args.mode != NormMode::Eval;
  Tensor mean = Tensor::empty({C}), invstd = Tensor::empty({C}), scale = Tensor::empty({C}), shift = Tensor::empty({C});
  norm_mean_invstd(mean, invstd, running_mean, running_var, args, d, x.shape(), "conv2d_bn_relu_input",
                   [&](float* m, float* v) { k::bn_relu_stats(m, v, x.value().data(), d); });
  k::bn_relu_scale_shift(scale.data(), shift.data(), mean.data(), invstd.data(), data_or_null(gamma),
                         data_or_null(beta), C);
  const k::ConvInputPreop pre{scale.data(), shift.data(), ca};
  Tensor y = Tensor::empty({s.N, s.Co, s.Ho(), s.Wo()});
  k::conv2d_forward_cat(y.data(), data_or_null(skip), x.value().data(), ca, w.value().data(), data_or_null(bias), s,
                        pre);
  return make_result(
      "conv2d+bn_relu_input", std::move(y), needs_grad({&skip, &x, &gamma, &beta, &w, &bias}),
      [skip, x, gamma, beta, w, bias, mean, invstd, scale, shift, s, d, ca, batch_stats](Node* out) {
        const float* dy = out->grad.data();
        const k::ConvInputPreop pre{scale.data(), shift.data(), ca};
        float* db = grad_or_null(bias);
        if (w.requires_grad())
          k::conv2d_backward_weight_cat(w.grad_buffer().data(), db, dy, data_or_null(skip), x.value().data(), ca, s,
                                        pre);
        else if (db)
          k::add_channel_sums(db, dy, s.N, s.Co, s.Ho() * s.Wo());
        const bool need_x = x.requires_grad() || gamma.requires_grad() || beta.requires_grad();
        float* dskip = grad_or_null(skip);
        if (!need_x && !dskip) return;
        // The gradient with respect to relu(batch_norm(x)), then through the batch norm. When x
        // has no gradient yet (its only consumer is this op), that buffer becomes x's gradient in
        // place: one full-size buffer fewer at the training step's peak.
        Tensor da = need_x ? Tensor::zeros(x.shape()) : Tensor();
        k::conv2d_backward_input_cat(dskip, need_x ? da.data() : nullptr, ca, dy, w.value().data(), s);
        if (need_x) {
          const bool in_place = x.requires_grad() && !x.grad().defined();
          k::bn_relu_backward_recompute(in_place ? da.data() : grad_or_null(x), grad_or_null(gamma), grad_or_null(beta),
                                        da.data(), x.value().data(), mean.data(), invstd.data(), data_or_null(gamma),
                                        scale.data(), shift.data(), d, batch_stats);
          if (in_place) x.grad() = da;
        }
      });
}

}  // namespace comac::ag
