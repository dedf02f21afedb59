#include <gtest/gtest.h>

#include <cmath>

#include "autograd/gradcheck.h"
#include "autograd/ops/basic.h"
#include "autograd/ops/softmax.h"
#include "autograd/tape.h"
#include "tests/support/error_text.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::ag;

namespace {
Tensor probs(int64_t N, int64_t C, Rng& rng) {
  Tensor p = test::random_tensor({N, C}, rng, 0.05f, 1.0f);
  for (int64_t i = 0; i < N; ++i) {
    float s = 0;
    for (int64_t c = 0; c < C; ++c) s += p[i * C + c];
    for (int64_t c = 0; c < C; ++c) p[i * C + c] /= s;
  }
  p[1] = 0.0f;  // one exact zero: the 0 log 0 term
  return p;
}
}  // namespace

TEST(Gradcheck, SoftmaxAndLogSoftmax) {
  Rng rng(1);
  Tensor z = test::random_tensor({6, 5}, rng, -3, 3);
  GradcheckResult r = gradcheck([](const std::vector<Var>& v) { return softmax(v[0]); }, {z});
  EXPECT_TRUE(r.ok) << r.worst;
  r = gradcheck([](const std::vector<Var>& v) { return log_softmax(v[0]); }, {z});
  EXPECT_TRUE(r.ok) << r.worst;
}

TEST(Gradcheck, CrossEntropyPlainWeightedIgnored) {
  Rng rng(2);
  Tensor z = test::random_tensor({8, 4}, rng, -3, 3), w = test::random_tensor({4}, rng, 0.2f, 2.0f);
  IntTensor y = IntTensor::empty({8});
  for (int i = 0; i < 8; ++i) y[i] = i % 3 == 2 ? -100 : i % 4;
  for (bool weighted : {false, true}) {
    GradcheckResult r = gradcheck(
        [&](const std::vector<Var>& v) { return cross_entropy(v[0], y, weighted ? w : Tensor()); }, {z});
    EXPECT_TRUE(r.ok) << "weighted " << weighted << ": " << r.worst;
  }
}

TEST(Gradcheck, SoftCrossEntropyEntropyKl) {
  Rng rng(3);
  Tensor z = test::random_tensor({7, 5}, rng, -3, 3), q = probs(7, 5, rng);
  std::vector<std::pair<const char*, VarFunction>> ops = {
      {"soft_cross_entropy", [&](const std::vector<Var>& v) { return soft_cross_entropy(v[0], q); }},
      {"soft_cross_entropy_rows", [&](const std::vector<Var>& v) { return soft_cross_entropy_rows(v[0], q); }},
      {"entropy", [](const std::vector<Var>& v) { return entropy(v[0]); }},
      {"entropy_mean", [](const std::vector<Var>& v) { return entropy_mean(v[0]); }},
      {"kl_div", [&](const std::vector<Var>& v) { return kl_div(q, v[0]); }},
      {"kl_div_rows", [&](const std::vector<Var>& v) { return kl_div_rows(q, v[0]); }},
  };
  for (auto& [name, f] : ops) {
    GradcheckResult r = gradcheck(f, {z});
    EXPECT_TRUE(r.ok) << name << ": " << r.worst;
  }
}

// CE of [0, ln 3] against class 1: -log(3/4). Through the tape, with the gradient.
TEST(CrossEntropyOp, HandComputedCase) {
  Tensor zt = Tensor::empty({1, 2});
  zt[0] = 0.0f;
  zt[1] = std::log(3.0f);
  Var z(zt, true);
  IntTensor y = IntTensor::full({1}, 1);
  Var loss = cross_entropy(z, y);
  EXPECT_NEAR(loss.value()[0], std::log(4.0 / 3.0), 1e-6);
  tape().backward(loss);
  EXPECT_NEAR(z.grad()[0], 0.25, 1e-6);
  EXPECT_NEAR(z.grad()[1], -0.25, 1e-6);
}

TEST(CrossEntropyOp, HugeLogitsAllIgnoredAndNaN) {
  Rng rng(4);
  // 1e4 logits: finite loss and gradient; softmax of a 1e4 row is a one-hot, no overflow.
  Tensor zt = test::random_tensor({50, 11}, rng, -1e4f, 1e4f);
  IntTensor y = IntTensor::empty({50});
  for (int i = 0; i < 50; ++i) y[i] = i % 11;
  Var z(zt, true);
  Var loss = cross_entropy(z, y);
  ASSERT_TRUE(std::isfinite(loss.value()[0]));
  tape().backward(loss);
  Tensor want = Tensor::zeros({50, 11});
  kernels::cross_entropy_backward_reference(want.data(), 1.0f, zt.data(), y.data(), nullptr, 50, 11);
  EXPECT_LE(test::max_scaled_error(z.grad(), want, 1e-6, 1e-4), 1.0);
  Var p = softmax(Var(zt));
  for (int64_t i = 0; i < p.numel(); ++i) ASSERT_TRUE(std::isfinite(p.value()[i]));
  EXPECT_TRUE(std::isfinite(entropy_mean(Var(zt)).value()[0]));
  EXPECT_TRUE(std::isfinite(kl_div(probs(50, 11, rng), Var(zt)).value()[0]));

  // Every point ignored: loss 0 and a zero gradient, no NaN.
  Var z2(test::random_tensor({5, 3}, rng), true);
  Var l2 = cross_entropy(z2, IntTensor::full({5}, -100));
  EXPECT_EQ(l2.value()[0], 0.0f);
  tape().backward(l2);
  for (int64_t i = 0; i < 15; ++i) ASSERT_EQ(z2.grad_buffer()[i], 0.0f);

  // A NaN logit reaches the loss (the caller's non-finite guard must see it).
  Tensor z3 = test::random_tensor({4, 3}, rng);
  z3[7] = NAN;
  EXPECT_TRUE(std::isnan(cross_entropy(Var(z3), IntTensor::full({4}, 1)).value()[0]));
  EXPECT_TRUE(std::isnan(entropy_mean(Var(z3)).value()[0]));
  EXPECT_TRUE(std::isnan(soft_cross_entropy(Var(z3), probs(4, 3, rng)).value()[0]));
  EXPECT_TRUE(std::isnan(kl_div(probs(4, 3, rng), Var(z3)).value()[0]));
}

TEST(SoftmaxOps, EmptyBatchIsZeroLoss) {
  Var z(Tensor::zeros({0, 4}), true);
  EXPECT_EQ(cross_entropy(z, IntTensor::zeros({0})).value()[0], 0.0f);
  EXPECT_EQ(entropy_mean(z).value()[0], 0.0f);
  EXPECT_EQ(kl_div(Tensor::zeros({0, 4}), z).value()[0], 0.0f);
}

TEST(SoftmaxOps, ShapeErrorsNameTheShapes) {
  Var z(Tensor::zeros({3, 4}));
  std::string m = test::error_text([&] { cross_entropy(z, IntTensor::zeros({4})); });
  EXPECT_NE(m.find("[4]"), std::string::npos) << m;
  EXPECT_NE(m.find("[3, 4]"), std::string::npos) << m;
  m = test::error_text([&] { cross_entropy(z, IntTensor::zeros({3}), Tensor::full({5}, 1.0f)); });
  EXPECT_NE(m.find("[5]"), std::string::npos) << m;
  m = test::error_text([&] { kl_div(Tensor::zeros({3, 5}), z); });
  EXPECT_NE(m.find("[3, 5]"), std::string::npos) << m;
  m = test::error_text([&] { softmax(Var(Tensor::zeros({2, 3, 4}))); });
  EXPECT_NE(m.find("[2, 3, 4]"), std::string::npos) << m;
  m = test::error_text([&] { cross_entropy(z, IntTensor::full({3}, 4)); });
  EXPECT_NE(m.find("label[0] = 4"), std::string::npos) << m;
}
