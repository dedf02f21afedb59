#include <gtest/gtest.h>

#include "autograd/gradcheck.h"
#include "autograd/ops/comac_ops.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::ag;

TEST(Gradcheck, L2Normalize) {
  Rng rng(4);
  Tensor x = test::random_tensor({6, 5}, rng, -2, 2);
  GradcheckResult r = gradcheck([](const std::vector<Var>& v) { return l2_normalize(v[0]); }, {x},
                                {.eps = 1e-3f, .atol = 1e-3, .rtol = 1e-2});
  EXPECT_TRUE(r.ok) << r.worst;
}

// The whole chain the method uses: raw features -> normalise -> contrastive against queues.
TEST(Gradcheck, ContrastiveThroughNormalisationEveryForm) {
  Rng rng(6);
  const int64_t K = 3, Nq = 4, F = 4, M = 5;
  Tensor x = test::random_tensor({M, F}, rng, -1, 1);
  Tensor q = test::random_tensor({K * Nq, F}, rng, -1, 1);
  IntTensor cls = IntTensor::empty({M});
  for (int64_t i = 0; i < M; ++i) cls[i] = static_cast<int32_t>(i % K);
  for (bool lr : {false, true})
    for (bool all : {false, true}) {
      kernels::ContrastiveArgs args{.log_ratio = lr, .temperature = 0.5f, .denominator_all = all};
      auto f = [&](const std::vector<Var>& v) { return class_contrastive(l2_normalize(v[0]), cls, q, K, args); };
      GradcheckResult r = gradcheck(f, {x}, {.eps = 1e-2f, .atol = 5e-4, .rtol = 1e-2});
      EXPECT_TRUE(r.ok) << "log_ratio " << lr << " all " << all << ": " << r.worst;
    }
}
