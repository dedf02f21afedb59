// conv2d / conv_transpose2d ops: finite-difference gradient checks at tiny sizes, forward
// against the direct-loop reference kernels (so stride and padding reach the kernel), shape
// errors, frozen-weight bias gradients, and the modules' PyTorch default initialisation.
#include <gtest/gtest.h>

#include <cmath>

#include "autograd/gradcheck.h"
#include "autograd/nn/conv2d.h"
#include "autograd/ops/basic.h"
#include "autograd/ops/conv.h"
#include "autograd/tape.h"
#include "kernels/conv2d.h"
#include "kernels/conv_transpose2d.h"
#include "tensor/error.h"
#include "tests/support/error_text.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::ag;

namespace {
}  // namespace

TEST(Gradcheck, Conv2dKernelSizesStridesPaddings) {
  Rng rng(41);
  struct Case {
    Shape x, w;
    int64_t stride, pad;
  };
  for (const Case& c : {Case{{2, 3, 5, 4}, {4, 3, 3, 3}, 1, 1}, Case{{1, 2, 6, 5}, {3, 2, 3, 3}, 2, 1},
                        Case{{2, 3, 5, 6}, {2, 3, 1, 1}, 2, 0}, Case{{1, 2, 6, 7}, {2, 2, 7, 7}, 1, 3},
                        Case{{1, 1, 4, 4}, {2, 1, 2, 2}, 1, 0}}) {
    Tensor x = test::random_tensor(c.x, rng), w = test::random_tensor(c.w, rng), b = test::random_tensor({c.w[0]}, rng);
    auto f = [&](const std::vector<Var>& v) { return conv2d(v[0], v[1], v[2], c.stride, c.pad); };
    GradcheckResult r = gradcheck(f, {x, w, b});
    EXPECT_TRUE(r.ok) << c.x.str() << " * " << c.w.str() << " s" << c.stride << " p" << c.pad << ": " << r.worst;
    EXPECT_EQ(r.checked, x.numel() + w.numel() + b.numel());
  }
}

TEST(Gradcheck, Conv2dWithoutBias) {
  Rng rng(42);
  Tensor x = test::random_tensor({1, 2, 4, 5}, rng), w = test::random_tensor({3, 2, 3, 3}, rng);
  GradcheckResult r = gradcheck([](const std::vector<Var>& v) { return conv2d(v[0], v[1], Var(), 1, 1); }, {x, w});
  EXPECT_TRUE(r.ok) << r.worst;
}

TEST(Gradcheck, ConvTranspose2d) {
  Rng rng(43);
  Tensor x = test::random_tensor({2, 3, 3, 4}, rng), w = test::random_tensor({3, 5, 2, 2}, rng),
         b = test::random_tensor({5}, rng);
  GradcheckResult r =
      gradcheck([](const std::vector<Var>& v) { return conv_transpose2d(v[0], v[1], v[2]); }, {x, w, b});
  EXPECT_TRUE(r.ok) << r.worst;
  GradcheckResult r2 =
      gradcheck([](const std::vector<Var>& v) { return conv_transpose2d(v[0], v[1], Var()); }, {x, w});
  EXPECT_TRUE(r2.ok) << r2.worst;
}

TEST(ConvOps, ForwardMatchesReferenceKernels) {
  Rng rng(44);
  Tensor x = test::random_tensor({2, 3, 9, 8}, rng), w = test::random_tensor({5, 3, 3, 3}, rng),
         b = test::random_tensor({5}, rng);
  Var y = conv2d(Var(x), Var(w), Var(b), 2, 1);
  ASSERT_EQ(y.shape(), (Shape{2, 5, 5, 4}));
  const kernels::Conv2dShape s{.N = 2, .Ci = 3, .H = 9, .W = 8, .Co = 5, .Kh = 3, .Kw = 3, .stride_h = 2,
                               .stride_w = 2, .pad_h = 1, .pad_w = 1};
  Tensor r = Tensor::empty(y.shape());
  kernels::conv2d_forward(r.data(), {.x = x.data()}, w.data(), b.data(), s, kernels::ConvAlgo::Reference);
  EXPECT_LE(test::max_scaled_error(y.value(), r, 1e-5, 1e-5), 1.0);

  Tensor wt = test::random_tensor({3, 4, 2, 2}, rng);
  Var z = conv_transpose2d(Var(x), Var(wt), Var());
  ASSERT_EQ(z.shape(), (Shape{2, 4, 18, 16}));
  Tensor rz = Tensor::empty(z.shape());
  kernels::conv_transpose2d_forward_reference(rz.data(), x.data(), wt.data(), nullptr, {.N = 2, .Ci = 3, .H = 9, .W = 8, .Co = 4});
  EXPECT_LE(test::max_scaled_error(z.value(), rz, 1e-5, 1e-5), 1.0);
}

// A frozen weight still passes gradients to the input and to a trainable bias (the bias
// gradient of sum(y) is the number of output pixels per channel).
TEST(ConvOps, FrozenWeightTrainableBias) {
  Rng rng(45);
  Var x(test::random_tensor({2, 3, 5, 5}, rng), true);
  Var w(test::random_tensor({4, 3, 3, 3}, rng), false), b(test::random_tensor({4}, rng), true);
  tape().backward(sum(conv2d(x, w, b, 1, 1)));
  for (int64_t c = 0; c < 4; ++c) EXPECT_FLOAT_EQ(b.grad()[c], 2 * 5 * 5);
  EXPECT_TRUE(x.grad().defined());
  EXPECT_FALSE(w.grad().defined());

  Var wt(test::random_tensor({3, 2, 2, 2}, rng), false), bt(test::random_tensor({2}, rng), true);
  tape().backward(sum(conv_transpose2d(x, wt, bt)));
  for (int64_t c = 0; c < 2; ++c) EXPECT_FLOAT_EQ(bt.grad()[c], 2 * 10 * 10);
}

TEST(ConvOps, ShapeErrorsNameTheShapes) {
  Var x(Tensor::zeros({1, 3, 8, 8})), w(Tensor::zeros({4, 2, 3, 3})), b(Tensor::zeros({5}));
  EXPECT_NE(test::error_text([&] { conv2d(x, w, Var(), 1, 1); }).find("input [1, 3, 8, 8] has 3 channels, weight [4, 2, 3, 3]"),
            std::string::npos)
      << test::error_text([&] { conv2d(x, w, Var(), 1, 1); });
  Var w3(Tensor::zeros({4, 3, 3, 3}));
  EXPECT_NE(test::error_text([&] { conv2d(x, w3, b, 1, 1); }).find("conv2d bias: shape [5], expected [4]"), std::string::npos);
  EXPECT_NE(test::error_text([&] { conv2d(Var(Tensor::zeros({3, 8, 8})), w3, Var(), 1, 1); }).find("[3, 8, 8]"),
            std::string::npos);
  EXPECT_NE(test::error_text([&] { conv2d(x, w3, Var(), 0, 1); }).find("stride must be positive"), std::string::npos);
  Var big(Tensor::zeros({4, 3, 11, 11}));
  EXPECT_NE(test::error_text([&] { conv2d(x, big, Var(), 1, 1); }).find("kernel larger than the padded input"),
            std::string::npos);
  Var wt(Tensor::zeros({3, 4, 3, 3}));
  EXPECT_NE(test::error_text([&] { conv_transpose2d(x, wt, Var()); }).find("[3, 4, 3, 3]"), std::string::npos);
  Var wt2(Tensor::zeros({2, 4, 2, 2}));
  EXPECT_NE(test::error_text([&] { conv_transpose2d(x, wt2, Var()); }).find("has 3 channels"), std::string::npos);
}

// PyTorch's default: kaiming_uniform(a = sqrt(5)) gives bound 1/sqrt(fan_in) for weight and bias,
// fan_in = weight.size(1) * kh * kw.
TEST(ConvModules, PyTorchDefaultInitBoundsAndShapes) {
  Rng rng(46);
  Conv2d conv(16, 32, 3, 2, 1, true, rng);
  ASSERT_EQ(conv.weight.value().shape(), (Shape{32, 16, 3, 3}));
  ASSERT_EQ(conv.bias.value().shape(), (Shape{32}));
  const float bound = 1.0f / std::sqrt(16.0f * 9.0f);
  float wmax = 0, bmax = 0;
  for (int64_t i = 0; i < conv.weight.value().numel(); ++i) wmax = std::max(wmax, std::fabs(conv.weight.value()[i]));
  for (int64_t i = 0; i < 32; ++i) bmax = std::max(bmax, std::fabs(conv.bias.value()[i]));
  EXPECT_LE(wmax, bound);
  EXPECT_GT(wmax, 0.98f * bound);  // 4608 uniform draws reach the bound
  EXPECT_LE(bmax, bound);
  EXPECT_GT(bmax, 0.7f * bound);
  EXPECT_EQ(conv.named_parameters().size(), 2u);
  EXPECT_EQ(conv.forward(Var(Tensor::zeros({1, 16, 9, 8}))).shape(), (Shape{1, 32, 5, 4}));

  Conv2d nob(3, 8, 7, 1, 3, false, rng);
  EXPECT_FALSE(nob.bias.defined());
  EXPECT_EQ(nob.named_parameters().size(), 1u);

  ConvTranspose2d up(64, 16, true, rng);
  ASSERT_EQ(up.weight.value().shape(), (Shape{64, 16, 2, 2}));
  const float ubound = 1.0f / std::sqrt(16.0f * 4.0f);  // fan_in from weight.size(1) = out channels
  float umax = 0;
  for (int64_t i = 0; i < up.weight.value().numel(); ++i) umax = std::max(umax, std::fabs(up.weight.value()[i]));
  EXPECT_LE(umax, ubound);
  EXPECT_GT(umax, 0.98f * ubound);
  EXPECT_EQ(up.forward(Var(Tensor::zeros({2, 64, 3, 5}))).shape(), (Shape{2, 16, 6, 10}));
}
