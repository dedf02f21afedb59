#include <gtest/gtest.h>

#include "autograd/gradcheck.h"
#include "autograd/nn/dropout.h"
#include "autograd/ops/concat.h"
#include "autograd/ops/dropout.h"
#include "autograd/tape.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::ag;

TEST(Gradcheck, Dropout) {
  Rng rng(1);
  Tensor x = test::random_tensor({4, 3, 5, 5}, rng);
  // A fresh generator per evaluation: every evaluation draws the same mask.
  GradcheckResult r = gradcheck(
      [](const std::vector<Var>& v) {
        Rng r(77);
        return dropout(v[0], 0.4f, r);
      },
      {x});
  EXPECT_TRUE(r.ok) << r.worst;
}

TEST(DropoutOp, IdentityWhenOffAndReproducibleWhenOn) {
  Rng rng(2);
  Var x(test::random_tensor({1000}, rng), true);
  Rng a(5);
  const auto before = a.state();
  EXPECT_EQ(dropout(x, 0.5f, a, false).node(), x.node()) << "eval mode must be the identity";
  EXPECT_EQ(dropout(x, 0.0f, a, true).node(), x.node()) << "p = 0 must be the identity";
  EXPECT_EQ(a.state(), before) << "the identity path must not draw from the generator";
  Rng b(5), c(5);
  Var y1 = dropout(x, 0.5f, b), y2 = dropout(x, 0.5f, c);
  EXPECT_TRUE(test::bitwise_equal(y1.value(), y2.value()));
  Var y3 = dropout(x, 0.5f, b);  // the generator moved on: another mask
  EXPECT_FALSE(test::bitwise_equal(y1.value(), y3.value()));
  // The gradient is the mask: 0 where dropped, 1 / (1 - p) where kept.
  tape().backward(y1, Tensor::full({1000}, 1.0f));
  for (int64_t i = 0; i < 1000; ++i) {
    if (y1.value()[i] == 0.0f)
      ASSERT_EQ(x.grad()[i], 0.0f);
    else
      ASSERT_FLOAT_EQ(x.grad()[i], 2.0f);
  }
  EXPECT_THROW(dropout(x, 1.5f, b), Error);
}

TEST(DropoutModule, FollowsTrainingMode) {
  Dropout d(0.4f, 9), d2(0.4f, 9);
  Rng rng(3);
  Var x(test::random_tensor({2, 8, 4, 4}, rng));
  Var y = d.forward(x);
  EXPECT_NE(y.node(), x.node());
  EXPECT_TRUE(test::bitwise_equal(y.value(), d2.forward(x).value())) << "same seed, same mask";
  d.set_training(false);
  EXPECT_EQ(d.forward(x).node(), x.node());
  EXPECT_THROW(Dropout(-0.1f), Error);
}

TEST(Gradcheck, ConcatRowsAndNchw) {
  Rng rng(4);
  for (auto [sa, sb] : {std::pair<Shape, Shape>{{3, 2}, {3, 5}}, {{2, 3, 4, 5}, {2, 1, 4, 5}}}) {
    Tensor a = test::random_tensor(sa, rng), b = test::random_tensor(sb, rng);
    GradcheckResult r = gradcheck([](const std::vector<Var>& v) { return concat(v[0], v[1]); }, {a, b});
    EXPECT_TRUE(r.ok) << sa.str() << " + " << sb.str() << ": " << r.worst;
  }
}

TEST(ConcatOp, ValuesAndShapeErrors) {
  Rng rng(5);
  Tensor a = test::random_tensor({2, 3, 4, 5}, rng), b = test::random_tensor({2, 2, 4, 5}, rng);
  Var y = concat(Var(a), Var(b));
  ASSERT_EQ(y.shape(), (Shape{2, 5, 4, 5}));
  for (int n = 0; n < 2; ++n)
    for (int c = 0; c < 5; ++c)
      for (int h = 0; h < 4; ++h)
        for (int w = 0; w < 5; ++w)
          ASSERT_EQ(y.value().at(n, c, h, w), c < 3 ? a.at(n, c, h, w) : b.at(n, c - 3, h, w));
  try {
    concat(Var(a), Var(Tensor::zeros({2, 2, 4, 6})));
    FAIL();
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("[2, 3, 4, 5]"), std::string::npos) << m;
    EXPECT_NE(m.find("[2, 2, 4, 6]"), std::string::npos) << m;
  }
  EXPECT_THROW(concat(Var(Tensor::zeros({2, 3})), Var(Tensor::zeros({3, 3}))), Error);
}
