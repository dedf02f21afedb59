// batch_norm_relu: finite-difference gradients (all norm modes, both layouts, with and without
// residual), and the same values and gradients as the unfused relu(add(batch_norm(x), r)).
#include <gtest/gtest.h>

#include <cmath>

#include "autograd/gradcheck.h"
#include "autograd/nn/batch_norm.h"
#include "autograd/ops/basic.h"
#include "autograd/ops/bn_relu.h"
#include "autograd/ops/norm.h"
#include "autograd/tape.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::ag;

namespace {
// Moves values that sit near the ReLU kink of the unfused reference away from it, so that
// central differences do not straddle it.
Tensor away_from_kink(const Tensor& x, const Tensor& r, const Shape& s, NormMode mode, bool residual) {
  Tensor out = x.clone();
  for (int pass = 0; pass < 20; ++pass) {
    Tensor rm = Tensor::zeros({s[1]}), rv = Tensor::full({s[1]}, 1.0f);
    NoGradGuard ng;
    Var z = batch_norm(Var(out), Var(), Var(), rm, rv, {.mode = mode});
    if (residual) z = add(z, Var(r));
    bool moved = false;
    for (int64_t i = 0; i < out.numel(); ++i)
      if (std::fabs(z.value()[i]) < 0.05f) out[i] += 0.37f, moved = true;
    if (!moved) break;
  }
  return out;
}
}  // namespace

TEST(Gradcheck, BatchNormReluAllModesLayoutsAndResidual) {
  Rng rng(5);
  for (NormMode mode : {NormMode::Train, NormMode::Eval, NormMode::BatchStats})
    for (Shape s : {Shape{6, 3}, Shape{2, 3, 2, 3}, Shape{1, 2, 3, 5}})
      for (bool residual : {false, true}) {
        Tensor r = test::random_tensor(s, rng);
        Tensor x = away_from_kink(test::random_tensor(s, rng, -2, 2), r, s, mode, residual);
        Tensor g = Tensor::full({s[1]}, 1.0f), b = Tensor::zeros({s[1]});
        auto f = [&, mode, residual](const std::vector<Var>& v) {
          Tensor m = Tensor::zeros({s[1]}), var = Tensor::full({s[1]}, 1.0f);
          return batch_norm_relu(v[0], v[1], v[2], m, var, {.mode = mode}, residual ? v[3] : Var());
        };
        GradcheckResult res = gradcheck(f, {x, g, b, r}, {.eps = 1e-3f, .atol = 3e-3, .rtol = 3e-2});
        EXPECT_TRUE(res.ok) << "mode " << int(mode) << " shape " << s.str() << " residual " << residual << ": "
                            << res.worst;
      }
}

TEST(BatchNormRelu, MatchesUnfusedCompositionInValueAndGradients) {
  Rng rng(6);
  const Shape s{1, 4, 9, 11};
  Tensor xt = test::random_tensor(s, rng, -2, 2), rt = test::random_tensor(s, rng), seed = test::random_tensor(s, rng);
  BatchNorm fused(4), plain(4);
  for (BatchNorm* bn : {&fused, &plain}) {
    Rng init(9);
    bn->gamma.value().copy_from(test::random_tensor({4}, init, 0.5f, 1.5f));
    bn->beta.value().copy_from(test::random_tensor({4}, init, -0.5f, 0.5f));
  }
  Var x1(xt.clone(), true), r1(rt.clone(), true), x2(xt.clone(), true), r2(rt.clone(), true);
  Var y1 = fused.forward_relu(x1, r1);
  tape().backward(y1, seed);
  Var y2 = relu(add(plain.forward(x2), r2));
  tape().backward(y2, seed);
  EXPECT_LE(test::max_scaled_error(y1.value(), y2.value(), 1e-5, 1e-5), 1.0);
  EXPECT_LE(test::max_scaled_error(x1.grad(), x2.grad(), 1e-5, 1e-4), 1.0);
  EXPECT_LE(test::max_scaled_error(r1.grad(), r2.grad(), 1e-6, 1e-6), 1.0);
  EXPECT_LE(test::max_scaled_error(fused.gamma.grad(), plain.gamma.grad(), 1e-4, 1e-4), 1.0);
  EXPECT_LE(test::max_scaled_error(fused.beta.grad(), plain.beta.grad(), 1e-4, 1e-4), 1.0);
  EXPECT_LE(test::max_scaled_error(fused.running_mean, plain.running_mean, 1e-6, 1e-5), 1.0);
  EXPECT_LE(test::max_scaled_error(fused.running_var, plain.running_var, 1e-6, 1e-5), 1.0);
}
