// conv2d_concat: finite-difference gradients (all inputs at an im2col size; the bias through
// the Winograd path, whose input and weight gradients the kernel tests hold to the reference
// kernels), and the same values and gradients as conv2d(concat(a, b)) on both paths.
#include <gtest/gtest.h>

#include "autograd/gradcheck.h"
#include "autograd/nn/conv2d.h"
#include "autograd/ops/concat.h"
#include "autograd/ops/conv.h"
#include "autograd/tape.h"
#include "kernels/conv2d.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::ag;

TEST(Gradcheck, Conv2dConcatSmall) {
  Rng rng(3);
  Tensor a = test::random_tensor({2, 2, 5, 4}, rng), b = test::random_tensor({2, 3, 5, 4}, rng);
  Tensor w = test::random_tensor({3, 5, 3, 3}, rng), bias = test::random_tensor({3}, rng);
  GradcheckResult r = gradcheck([](const std::vector<Var>& v) { return conv2d_concat(v[0], v[1], v[2], v[3], 1, 1); },
                                {a, b, w, bias});
  EXPECT_TRUE(r.ok) << r.worst;
}

TEST(Gradcheck, Conv2dConcatWinogradBias) {
  Rng rng(4);
  const kernels::Conv2dShape s{.N = 1, .Ci = 32, .H = 32, .W = 33, .Co = 16, .Kh = 3, .Kw = 3, .pad_h = 1, .pad_w = 1};
  ASSERT_EQ(kernels::conv2d_auto_algo(s, {}), kernels::ConvAlgo::Winograd4);
  Tensor a = test::random_tensor({1, 16, 32, 33}, rng), b = test::random_tensor({1, 16, 32, 33}, rng);
  Tensor w = test::random_tensor({16, 32, 3, 3}, rng, -0.1f, 0.1f), bias = test::random_tensor({16}, rng);
  GradcheckResult r = gradcheck([](const std::vector<Var>& v) { return conv2d_concat(v[0], v[1], v[2], v[3], 1, 1); },
                                {a, b, w, bias}, {.eps = 1e-2f, .atol = 2e-2, .rtol = 2e-2}, {false, false, false, true});
  EXPECT_TRUE(r.ok) << r.worst;
}

TEST(Conv2dConcat, MatchesConvOfConcatenation) {
  Rng rng(5);
  for (auto [h, w] : {std::pair<int64_t, int64_t>{40, 30}, {7, 9}}) {  // Winograd, im2col
    Tensor at = test::random_tensor({1, 16, h, w}, rng), bt = test::random_tensor({1, 24, h, w}, rng);
    Tensor seed = test::random_tensor({1, 20, h, w}, rng);
    Rng init(6);
    Conv2d conv(40, 20, 3, 1, 1, true, init);
    Var a1(at.clone(), true), b1(bt.clone(), true), a2(at.clone(), true), b2(bt.clone(), true);
    Var y1 = conv.forward_concat(a1, b1);
    tape().backward(y1, seed);
    Tensor gw1 = conv.weight.grad().clone(), gb1 = conv.bias.grad().clone();
    conv.zero_grad();
    Var y2 = conv.forward(concat(a2, b2));
    tape().backward(y2, seed);
    EXPECT_LE(test::max_scaled_error(y1.value(), y2.value(), 1e-5, 1e-5), 1.0);
    EXPECT_LE(test::max_scaled_error(a1.grad(), a2.grad(), 1e-5, 1e-5), 1.0);
    EXPECT_LE(test::max_scaled_error(b1.grad(), b2.grad(), 1e-5, 1e-5), 1.0);
    EXPECT_LE(test::max_scaled_error(gw1, conv.weight.grad(), 1e-4, 1e-5), 1.0);
    EXPECT_LE(test::max_scaled_error(gb1, conv.bias.grad(), 1e-4, 1e-5), 1.0);
  }
}
