// conv2d_bn_relu_input: finite-difference gradients (all inputs, with and without a skip, the
// three norm modes, at an im2col size), and the same values and gradients as the unfused
// conv(concat(skip, batch_norm_relu(x))) on the im2col and Winograd paths. Its read-out at
// pixels (conv2d_bn_relu_input_at): finite differences, and the full-map op gathered there.
#include <gtest/gtest.h>

#include <cmath>

#include "autograd/gradcheck.h"
#include "autograd/nn/batch_norm.h"
#include "autograd/nn/conv2d.h"
#include "autograd/ops/bn_relu.h"
#include "autograd/ops/concat.h"
#include "autograd/ops/conv_bn_relu.h"
#include "autograd/ops/gather.h"
#include "autograd/tape.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::ag;

namespace {
// Keeps x [1, C, H, W] away from where batch_norm(x) crosses zero (the ReLU kink; beta = 0),
// where finite differences are meaningless: the channel mean for batch statistics, 0 for
// the running ones.
void away_from_relu_kink(Tensor& x) {
  const int64_t C = x.size(1), HW = x.size(2) * x.size(3);
  for (int pass = 0; pass < 10; ++pass)
    for (int64_t c = 0; c < C; ++c) {
      double m = 0;
      for (int64_t i = 0; i < HW; ++i) m += x[c * HW + i] / static_cast<double>(HW);
      for (int64_t i = 0; i < HW; ++i) {
        float& v = x[c * HW + i];
        if (std::fabs(v - m) < 0.1 || std::fabs(v) < 0.1f) v += 0.25f;
      }
    }
}
}  // namespace

TEST(Gradcheck, Conv2dBnReluInput) {
  Rng rng(7);
  for (NormMode mode : {NormMode::Train, NormMode::Eval, NormMode::BatchStats})
    for (bool with_skip : {false, true}) {
      Tensor skip = test::random_tensor({1, 2, 5, 6}, rng), x = test::random_tensor({1, 3, 5, 6}, rng, -2, 2);
      away_from_relu_kink(x);
      Tensor g = test::random_tensor({3}, rng, 0.5f, 1.5f), b = Tensor::zeros({3});
      Tensor w = test::random_tensor({4, (with_skip ? 2 : 0) + 3, 3, 3}, rng), bias = test::random_tensor({4}, rng);
      auto f = [&, mode, with_skip](const std::vector<Var>& v) {
        Tensor rm = Tensor::zeros({3}), rv = Tensor::full({3}, 1.0f);
        return conv2d_bn_relu_input(with_skip ? v[0] : Var(), v[1], v[2], v[3], rm, rv, {.mode = mode}, v[4], v[5]);
      };
      GradcheckResult r = gradcheck(f, {skip, x, g, b, w, bias}, {.eps = 1e-3f, .atol = 3e-3, .rtol = 3e-2},
                                    {with_skip, true, true, true, true, true});
      EXPECT_TRUE(r.ok) << "mode " << int(mode) << " skip " << with_skip << ": " << r.worst;
    }
}

TEST(Conv2dBnReluInput, MatchesUnfusedConvOfBatchNormRelu) {
  Rng rng(8);
  for (auto [h, w] : {std::pair<int64_t, int64_t>{40, 30}, {7, 9}})  // Winograd, im2col
    for (bool with_skip : {false, true}) {
      const int64_t cs = with_skip ? 16 : 0;
      Tensor st = test::random_tensor({1, 16, h, w}, rng), xt = test::random_tensor({1, 24, h, w}, rng, -2, 2);
      Tensor seed = test::random_tensor({1, 20, h, w}, rng);
      Rng init(9);
      Conv2d conv(cs + 24, 20, 3, 1, 1, true, init);
      BatchNorm bn1(24), bn2(24);
      for (BatchNorm* bn : {&bn1, &bn2}) {
        Rng r(10);
        bn->gamma.value().copy_from(test::random_tensor({24}, r, 0.5f, 1.5f));
        bn->beta.value().copy_from(test::random_tensor({24}, r, -0.5f, 0.5f));
      }
      Var s1(st.clone(), true), x1(xt.clone(), true), s2(st.clone(), true), x2(xt.clone(), true);
      Var y1 = conv.forward_bn_relu_input(bn1, x1, with_skip ? s1 : Var());
      tape().backward(y1, seed);
      Tensor gw1 = conv.weight.grad().clone(), gb1 = conv.bias.grad().clone();
      conv.zero_grad();
      Var a = bn2.forward_relu(x2);
      Var y2 = conv.forward(with_skip ? concat(s2, a) : a);
      tape().backward(y2, seed);
      const std::string where = std::to_string(h) + "x" + std::to_string(w) + " skip " + std::to_string(with_skip);
      EXPECT_LE(test::max_scaled_error(y1.value(), y2.value(), 1e-5, 1e-5), 1.0) << where;
      EXPECT_LE(test::max_scaled_error(x1.grad(), x2.grad(), 1e-5, 1e-4), 1.0) << where;
      if (with_skip) {
        EXPECT_LE(test::max_scaled_error(s1.grad(), s2.grad(), 1e-5, 1e-5), 1.0) << where;
      }
      EXPECT_LE(test::max_scaled_error(gw1, conv.weight.grad(), 1e-4, 1e-4), 1.0) << where;
      EXPECT_LE(test::max_scaled_error(gb1, conv.bias.grad(), 1e-4, 1e-5), 1.0) << where;
      EXPECT_LE(test::max_scaled_error(bn1.gamma.grad(), bn2.gamma.grad(), 1e-4, 1e-4), 1.0) << where;
      EXPECT_LE(test::max_scaled_error(bn1.beta.grad(), bn2.beta.grad(), 1e-4, 1e-4), 1.0) << where;
      EXPECT_LE(test::max_scaled_error(bn1.running_var, bn2.running_var, 1e-6, 1e-5), 1.0) << where;
    }
}

TEST(Conv2dBnReluInput, MixIsEvalWithTheFoldedStatistics) {
  // The conv's BN + ReLU input under Mix: the values and gradients of Eval on the running
  // statistics that Mix leaves behind (its gradient treats them as constants).
  Rng rng(23);
  Tensor xt = test::random_tensor({1, 8, 9, 11}, rng, -2, 2), seed = test::random_tensor({1, 6, 9, 11}, rng);
  Rng init(24);
  Conv2d conv(8, 6, 3, 1, 1, true, init);
  BatchNorm mix(8), eval(8);
  mix.set_norm_mode(NormMode::Mix, 0.3f);
  Var x1(xt.clone(), true);
  Var y1 = conv.forward_bn_relu_input(mix, x1, Var());
  tape().backward(y1, seed);
  Tensor gw1 = conv.weight.grad().clone();
  conv.zero_grad();
  eval.running_mean.copy_from(mix.running_mean);  // what Mix folded in
  eval.running_var.copy_from(mix.running_var);
  EXPECT_FALSE(test::bitwise_equal(mix.running_mean, BatchNorm(8).running_mean));
  eval.set_norm_mode(NormMode::Eval);
  Var x2(xt.clone(), true);
  Var y2 = conv.forward_bn_relu_input(eval, x2, Var());
  tape().backward(y2, seed);
  EXPECT_LE(test::max_scaled_error(y1.value(), y2.value(), 1e-5, 1e-5), 1.0);
  EXPECT_LE(test::max_scaled_error(x1.grad(), x2.grad(), 1e-5, 1e-4), 1.0);
  EXPECT_LE(test::max_scaled_error(gw1, conv.weight.grad(), 1e-4, 1e-4), 1.0);
  tape().reset();
}

// The pixel read-out: finite differences through the conv and the batch norm (whose batch
// statistics are still over the whole map, so every x has a gradient).
TEST(Gradcheck, Conv2dBnReluInputAtPixels) {
  Rng rng(17);
  IntTensor px = IntTensor::empty({5, 2});
  const int32_t at[5][2] = {{0, 0}, {4, 5}, {2, 3}, {2, 3}, {0, 5}};  // corners, a repeat
  for (int i = 0; i < 5; ++i) px[2 * i] = at[i][0], px[2 * i + 1] = at[i][1];
  for (NormMode mode : {NormMode::Train, NormMode::Eval}) {
    Tensor skip = test::random_tensor({1, 2, 5, 6}, rng), x = test::random_tensor({1, 3, 5, 6}, rng, -2, 2);
    away_from_relu_kink(x);
    Tensor g = test::random_tensor({3}, rng, 0.5f, 1.5f), b = Tensor::zeros({3});
    Tensor w = test::random_tensor({4, 5, 3, 3}, rng), bias = test::random_tensor({4}, rng);
    auto f = [&, mode](const std::vector<Var>& v) {
      Tensor rm = Tensor::zeros({3}), rv = Tensor::full({3}, 1.0f);
      return conv2d_bn_relu_input_at(v[0], v[1], v[2], v[3], rm, rv, {.mode = mode}, v[4], v[5], px);
    };
    GradcheckResult r = gradcheck(f, {skip, x, g, b, w, bias}, {.eps = 1e-3f, .atol = 3e-3, .rtol = 3e-2});
    EXPECT_TRUE(r.ok) << "mode " << int(mode) << ": " << r.worst;
  }
}

// The read-out at pixels = the full-map op (Winograd at this size) gathered at them: values,
// every gradient, and the running statistics.
TEST(Conv2dBnReluInputAt, MatchesTheFullMapGatheredAtThePixels) {
  Rng rng(18);
  const int64_t h = 40, w = 30, M = 700;
  IntTensor px = IntTensor::empty({M, 2});
  for (int64_t m = 0; m < M; ++m) {
    px[2 * m] = static_cast<int32_t>(m == 0 ? h - 1 : rng.below(h));
    px[2 * m + 1] = static_cast<int32_t>(m == 0 ? w - 1 : rng.below(w));
  }
  Tensor st = test::random_tensor({1, 16, h, w}, rng), xt = test::random_tensor({1, 24, h, w}, rng, -2, 2);
  Tensor seed = test::random_tensor({M, 20}, rng);
  Rng init(19);
  Conv2d conv(40, 20, 3, 1, 1, true, init);
  BatchNorm bn1(24), bn2(24);
  for (BatchNorm* bn : {&bn1, &bn2}) {
    Rng r(20);
    bn->gamma.value().copy_from(test::random_tensor({24}, r, 0.5f, 1.5f));
    bn->beta.value().copy_from(test::random_tensor({24}, r, -0.5f, 0.5f));
  }
  Var s1(st.clone(), true), x1(xt.clone(), true), s2(st.clone(), true), x2(xt.clone(), true);
  Var y1 = conv.forward_bn_relu_input_at(bn1, x1, s1, px);
  tape().backward(y1, seed);
  Tensor gw1 = conv.weight.grad().clone(), gb1 = conv.bias.grad().clone();
  conv.zero_grad();
  Var y2 = gather_pixels(conv.forward_bn_relu_input(bn2, x2, s2), px);
  tape().backward(y2, seed);
  EXPECT_LE(test::max_scaled_error(y1.value(), y2.value(), 1e-5, 1e-4), 1.0);
  EXPECT_LE(test::max_scaled_error(x1.grad(), x2.grad(), 1e-5, 1e-4), 1.0);
  EXPECT_LE(test::max_scaled_error(s1.grad(), s2.grad(), 1e-5, 1e-4), 1.0);
  // Winograd (the full map) against a direct GEMM (the pixels) over 700 points: ~1e-4 apart.
  EXPECT_LE(test::max_scaled_error(gw1, conv.weight.grad(), 3e-4, 3e-4), 1.0);
  EXPECT_LE(test::max_scaled_error(gb1, conv.bias.grad(), 1e-4, 1e-5), 1.0);
  EXPECT_LE(test::max_scaled_error(bn1.gamma.grad(), bn2.gamma.grad(), 1e-4, 1e-4), 1.0);
  EXPECT_LE(test::max_scaled_error(bn1.beta.grad(), bn2.beta.grad(), 1e-4, 1e-4), 1.0);
  EXPECT_TRUE(test::bitwise_equal(bn1.running_mean, bn2.running_mean));
  EXPECT_TRUE(test::bitwise_equal(bn1.running_var, bn2.running_var));
}
