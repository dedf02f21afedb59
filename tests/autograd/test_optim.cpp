#include <gtest/gtest.h>

#include <cmath>

#include "autograd/nn/module.h"
#include "autograd/optim/optimizer.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::ag;

namespace {
struct TwoParams : Module {
  Parameter w, g;
  Tensor running;
  TwoParams() {
    w.init(Tensor::full({3}, 1.0f), ParamKind::Weight);
    g.init(Tensor::full({2}, 0.5f), ParamKind::NormAffine);
    running = Tensor::full({2}, 2.0f);
    register_parameter("w", &w);
    register_parameter("g", &g);
    register_buffer("running", &running);
  }
};
struct Outer : Module {
  TwoParams a, b;
  Outer() {
    register_module("a", &a);
    register_module("b", &b);
  }
};
}  // namespace

// Adam against the update written out by hand from Kingma & Ba (bias-corrected).
TEST(Adam, MatchesHandComputedUpdates) {
  TwoParams m;
  AdamOptions o{.lr = 0.1f, .beta1 = 0.9f, .beta2 = 0.999f, .eps = 1e-8f};
  Adam adam({&m.w}, o);
  double w = 1.0, mom = 0, vel = 0;
  const double grads[] = {0.5, -1.0, 2.0, 0.25};
  for (int t = 1; t <= 4; ++t) {
    m.w.grad().fill(static_cast<float>(grads[t - 1]));
    ASSERT_TRUE(adam.step());
    mom = 0.9 * mom + 0.1 * grads[t - 1];
    vel = 0.999 * vel + 0.001 * grads[t - 1] * grads[t - 1];
    double mhat = mom / (1 - std::pow(0.9, t)), vhat = vel / (1 - std::pow(0.999, t));
    w -= 0.1 * mhat / (std::sqrt(vhat) + 1e-8);
    EXPECT_NEAR(m.w.value()[0], w, 1e-5) << "step " << t;
  }
}

TEST(Adam, NonFiniteGradientSkipsTheStep) {
  TwoParams m;
  Adam adam({&m.w});
  m.w.grad().fill(1.0f);
  m.w.grad()[1] = NAN;
  Tensor before = m.w.value().clone();
  EXPECT_FALSE(adam.step());
  EXPECT_TRUE(test::bitwise_equal(m.w.value(), before));
  EXPECT_EQ(adam.steps(), 0);
}

TEST(Sgd, MomentumMatchesHandComputed) {
  TwoParams m;
  Sgd sgd({&m.w}, {.lr = 0.1f, .momentum = 0.9f});
  double w = 1.0, buf = 0;
  for (int t = 0; t < 3; ++t) {
    m.w.grad().fill(1.0f);
    sgd.step();
    buf = t == 0 ? 1.0 : 0.9 * buf + 1.0;
    w -= 0.1 * buf;
    EXPECT_NEAR(m.w.value()[0], w, 1e-6);
  }
}

TEST(Module, NamesGroupsAndEma) {
  Outer t, s;
  auto names = t.named_parameters();
  ASSERT_EQ(names.size(), 4u);
  EXPECT_EQ(names[0].name, "a.w");
  EXPECT_EQ(names[3].name, "b.g");
  EXPECT_EQ(t.parameters(ParamGroup::NormAffine).size(), 2u);
  EXPECT_EQ(t.named_buffers()[1].name, "b.running");
  s.a.w.value().fill(3.0f);
  s.b.running.fill(4.0f);
  ema_update(t, s, 0.75f);
  EXPECT_FLOAT_EQ(t.a.w.value()[0], 0.75f * 1.0f + 0.25f * 3.0f);
  EXPECT_FLOAT_EQ(t.b.running[0], 0.75f * 2.0f + 0.25f * 4.0f);
  EXPECT_FLOAT_EQ(t.a.g.value()[0], 0.5f);
  t.set_trainable(ParamGroup::NormAffine);
  EXPECT_FALSE(t.a.w.requires_grad());
  EXPECT_TRUE(t.a.g.requires_grad());
}
