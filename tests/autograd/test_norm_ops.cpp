#include <gtest/gtest.h>

#include <cmath>

#include "autograd/gradcheck.h"
#include "autograd/nn/batch_norm.h"
#include "autograd/ops/basic.h"
#include "autograd/ops/norm.h"
#include "autograd/tape.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::ag;

TEST(Gradcheck, BatchNormAllModesBothLayouts) {
  Rng rng(3);
  for (NormMode mode : {NormMode::Train, NormMode::Eval, NormMode::BatchStats}) {
    for (Shape s : {Shape{6, 3}, Shape{2, 3, 2, 3}}) {
      Tensor x = test::random_tensor(s, rng, -2, 2), g = test::random_tensor({3}, rng, 0.5f, 1.5f),
             b = test::random_tensor({3}, rng);
      Tensor rm = test::random_tensor({3}, rng), rv = test::random_tensor({3}, rng, 0.5f, 2.0f);
      auto f = [&, mode](const std::vector<Var>& v) {
        Tensor m = rm.clone(), var = rv.clone();  // running stats must not drift between evaluations
        return batch_norm(v[0], v[1], v[2], m, var, {.mode = mode, .momentum = 0.1f, .eps = 1e-5f});
      };
      GradcheckResult r = gradcheck(f, {x, g, b}, {.eps = 1e-2f, .atol = 3e-3, .rtol = 3e-2});
      EXPECT_TRUE(r.ok) << "mode " << int(mode) << " shape " << s.str() << ": " << r.worst;
    }
  }
}

TEST(Gradcheck, Relu) {
  Rng rng(8);
  Tensor x = test::random_tensor({20}, rng);
  for (int64_t i = 0; i < 20; ++i)
    if (std::fabs(x[i]) < 0.05f) x[i] = 0.3f;  // away from the kink
  GradcheckResult r = gradcheck([](const std::vector<Var>& v) { return relu(v[0]); }, {x});
  EXPECT_TRUE(r.ok) << r.worst;
}

TEST(BatchNormModule, ModesTouchRunningStatsAsSpecified) {
  BatchNorm bn(2, 1e-5f, 0.5f);
  Tensor x = Tensor::empty({4, 2});
  for (int i = 0; i < 8; ++i) x[i] = static_cast<float>(i);
  bn.set_norm_mode(NormMode::BatchStats);
  Var y = bn.forward(Var(x));
  EXPECT_FLOAT_EQ(bn.running_mean[0], 0.0f) << "test-time batch stats leave running stats alone";
  double s = 0;
  for (int i = 0; i < 4; ++i) s += y.value()[i * 2];
  EXPECT_NEAR(s, 0.0, 1e-5);
  bn.set_norm_mode(NormMode::Train);
  bn.forward(Var(x));
  EXPECT_FLOAT_EQ(bn.running_mean[0], 0.5f * 3.0f);  // channel 0 mean of 0,2,4,6 = 3
  bn.set_norm_mode(NormMode::Eval);
  Var z = bn.forward(Var(x));
  EXPECT_NEAR(z.value()[0], (0.0f - 1.5f) / std::sqrt(bn.running_var[0] + 1e-5f), 1e-5);
}

TEST(BatchNormModule, MixFoldsTheBatchIntoTheRunningStatsThenNormalisesWithThem) {
  // Hand case: channel 0 holds 0, 2, 4, 6 (mean 3, unbiased variance 20/3); running 0 and 1;
  // mix momentum 0.25 (the module's own 0.5 is pre-training's, unused under Mix).
  BatchNorm bn(2, 1e-5f, 0.5f);
  Tensor x = Tensor::empty({4, 2});
  for (int i = 0; i < 8; ++i) x[i] = static_cast<float>(i);
  bn.set_norm_mode(NormMode::Mix, 0.25f);
  Var y = bn.forward(Var(x));
  const double rm = 0.25 * 3.0, rv = 0.75 + 0.25 * 20.0 / 3.0;
  EXPECT_NEAR(bn.running_mean[0], rm, 1e-6);
  EXPECT_NEAR(bn.running_var[0], rv, 1e-6);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(y.value()[i * 2], (2.0 * i - rm) / std::sqrt(rv + 1e-5), 1e-5) << i;
  EXPECT_THROW(bn.set_norm_mode(NormMode::Mix, 0.0f), Error);
  EXPECT_THROW(bn.set_norm_mode(NormMode::Mix, 1.5f), Error);
}

// Under Mix every fused form (batch_norm, batch_norm_relu, the conv's BN + ReLU input) gives the
// values and gradients of Eval with running statistics folded by hand beforehand: the folded
// statistics are constants for the gradient.
TEST(BatchNormModule, MixIsEvalWithTheFoldedStatisticsInEveryForm) {
  Rng rng(21);
  const int64_t C = 5;
  Tensor xt = test::random_tensor({2, C, 6, 7}, rng, -2, 2), seed = test::random_tensor({2, C, 6, 7}, rng);
  Tensor rm0 = test::random_tensor({C}, rng), rv0 = test::random_tensor({C}, rng, 0.5f, 2.0f);
  // The fold, by hand in double: per channel mean and unbiased variance over N * H * W.
  const float m = 0.2f;
  Tensor rm1 = rm0.clone(), rv1 = rv0.clone();
  const int64_t count = 2 * 6 * 7;
  for (int64_t c = 0; c < C; ++c) {
    double s = 0, s2 = 0;
    for (int64_t n = 0; n < 2; ++n)
      for (int64_t i = 0; i < 42; ++i) s += xt[(n * C + c) * 42 + i];
    const double mean = s / count;
    for (int64_t n = 0; n < 2; ++n)
      for (int64_t i = 0; i < 42; ++i) s2 += std::pow(xt[(n * C + c) * 42 + i] - mean, 2);
    rm1[c] = static_cast<float>((1 - m) * rm0[c] + m * mean);
    rv1[c] = static_cast<float>((1 - m) * rv0[c] + m * s2 / (count - 1));
  }
  for (int form = 0; form < 2; ++form) {
    BatchNorm mix(C), eval(C);
    for (BatchNorm* bn : {&mix, &eval}) {
      Rng r(22);
      bn->gamma.value().copy_from(test::random_tensor({C}, r, 0.5f, 1.5f));
      bn->beta.value().copy_from(test::random_tensor({C}, r, -0.5f, 0.5f));
    }
    mix.running_mean.copy_from(rm0);
    mix.running_var.copy_from(rv0);
    eval.running_mean.copy_from(rm1);
    eval.running_var.copy_from(rv1);
    mix.set_norm_mode(NormMode::Mix, m);
    eval.set_norm_mode(NormMode::Eval);
    Var x1(xt.clone(), true), x2(xt.clone(), true);
    Var y1 = form == 0 ? mix.forward(x1) : mix.forward_relu(x1);
    tape().backward(y1, seed);
    Var y2 = form == 0 ? eval.forward(x2) : eval.forward_relu(x2);
    tape().backward(y2, seed);
    EXPECT_LE(test::max_scaled_error(mix.running_mean, rm1, 1e-6, 1e-5), 1.0) << form;
    EXPECT_LE(test::max_scaled_error(mix.running_var, rv1, 1e-6, 1e-5), 1.0) << form;
    EXPECT_LE(test::max_scaled_error(y1.value(), y2.value(), 1e-5, 1e-4), 1.0) << form;
    EXPECT_LE(test::max_scaled_error(x1.grad(), x2.grad(), 1e-5, 1e-4), 1.0) << form;
    EXPECT_LE(test::max_scaled_error(mix.gamma.grad(), eval.gamma.grad(), 1e-4, 1e-4), 1.0) << form;
    tape().reset();
  }
}
