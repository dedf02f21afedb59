#include <gtest/gtest.h>

#include "autograd/gradcheck.h"
#include "autograd/nn/batch_norm.h"
#include "autograd/ops/basic.h"
#include "autograd/ops/norm.h"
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
