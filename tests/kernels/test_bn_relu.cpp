// Fused BN (+ residual) + ReLU kernels against double-precision references: statistics,
// forward and backward over layouts (rows, NCHW with one or several images) and plane sizes
// around the 512-value block and the 16 lanes, with and without residual / affine, batch and
// running statistics; a large mean offset (the shifted sums); bit identity at 1 and 2 threads.
#include <gtest/gtest.h>

#include <algorithm>

#include "kernels/batch_norm.h"
#include "kernels/bn_relu.h"
#include "tests/kernels/thread_counts.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::kernels;

namespace {
struct Case {
  int64_t outer, C, inner;
};
const Case kCases[] = {{7, 5, 1},  {1, 3, 1},    {1, 4, 7},   {2, 3, 16}, {1, 2, 17},
                       {3, 2, 511}, {1, 3, 512}, {2, 2, 513}, {1, 2, 1500}};

struct Data {
  Tensor x, r, dy, gamma, beta, mean, var, invstd;
};
Data make(const Case& c, Rng& rng, float offset) {
  Data t;
  t.x = test::random_tensor({c.outer * c.C * c.inner}, rng, -2.0f + offset, 2.0f + offset);
  t.r = test::random_tensor(t.x.shape(), rng, -1.0f, 1.0f);
  t.dy = test::random_tensor(t.x.shape(), rng);
  t.gamma = test::random_tensor({c.C}, rng, 0.5f, 1.5f);
  t.beta = test::random_tensor({c.C}, rng, -0.5f, 0.5f);
  t.mean = Tensor::empty({c.C}), t.var = Tensor::empty({c.C}), t.invstd = Tensor::empty({c.C});
  return t;
}
BnDims dims(const Case& c) { return {.outer = c.outer, .channels = c.C, .inner = c.inner}; }
}  // namespace

TEST(BnRelu, StatisticsMatchReferenceIncludingALargeMean) {
  Rng rng(1);
  for (const Case& c : kCases)
    for (float offset : {0.0f, 1000.0f}) {
      Data t = make(c, rng, offset);
      Tensor rm = t.mean.clone(), rv = t.var.clone();
      bn_relu_stats(t.mean.data(), t.var.data(), t.x.data(), dims(c));
      batch_norm_stats_reference(rm.data(), rv.data(), t.x.data(), dims(c));
      // Values within 2 of the offset: the mean to float rounding of the offset, the variance
      // (about 4/3) to 1e-4 relative even at offset 1000 (unshifted float sums would lose it).
      EXPECT_LE(test::max_scaled_error(t.mean, rm, 1e-6 + 2e-7 * offset, 0), 1.0) << c.outer << "x" << c.C << "x" << c.inner;
      EXPECT_LE(test::max_scaled_error(t.var, rv, 1e-6, 1e-4), 1.0) << c.outer << "x" << c.C << "x" << c.inner
                                                                    << " offset " << offset;
    }
}

TEST(BnRelu, ForwardAndBackwardMatchReference) {
  Rng rng(2);
  for (const Case& c : kCases)
    for (int variant = 0; variant < 4; ++variant) {
      const bool residual = variant & 1, affine = variant & 2, batch_stats = variant != 2;
      Data t = make(c, rng, 0.0f);
      const BnDims d = dims(c);
      const float* r = residual ? t.r.data() : nullptr;
      const float* g = affine ? t.gamma.data() : nullptr;
      const float* b = affine ? t.beta.data() : nullptr;
      Tensor y = Tensor::empty(t.x.shape()), yr = y.clone();
      bn_relu_forward_batch(y.data(), t.mean.data(), t.var.data(), t.invstd.data(), t.x.data(), r, g, b, 1e-5f, d);
      bn_relu_forward_reference(yr.data(), t.x.data(), r, t.mean.data(), t.invstd.data(), g, b, d);
      const std::string where = std::to_string(c.outer) + "x" + std::to_string(c.C) + "x" + std::to_string(c.inner) +
                                " variant " + std::to_string(variant);
      // Float rounding of x * s + t, s = gamma * invstd (large when a small plane has little spread).
      double smax = 0;
      for (int64_t ch = 0; ch < c.C; ++ch) smax = std::max(smax, double(t.invstd[ch]) * (g ? g[ch] : 1.0f));
      ASSERT_LE(test::max_scaled_error(y, yr, 2e-6 * (1.0 + 4.0 * smax), 1e-5), 1.0) << where;
      Tensor ya = Tensor::empty(t.x.shape());  // the separate apply gives the same bits
      bn_relu_apply(ya.data(), t.x.data(), r, t.mean.data(), t.invstd.data(), g, b, d);
      ASSERT_TRUE(test::bitwise_equal(y, ya)) << where;

      Tensor dx = test::random_tensor(t.x.shape(), rng), dr = test::random_tensor(t.x.shape(), rng);
      Tensor dg = test::random_tensor({c.C}, rng), db = test::random_tensor({c.C}, rng);
      Tensor dxr = dx.clone(), drr = dr.clone(), dgr = dg.clone(), dbr = db.clone();
      bn_relu_backward(dx.data(), residual ? dr.data() : nullptr, dg.data(), db.data(), t.dy.data(), y.data(),
                       t.x.data(), t.mean.data(), t.invstd.data(), g, d, batch_stats);
      bn_relu_backward_reference(dxr.data(), residual ? drr.data() : nullptr, dgr.data(), dbr.data(), t.dy.data(),
                                 y.data(), t.x.data(), t.mean.data(), t.invstd.data(), g, d, batch_stats);
      const double n = static_cast<double>(c.outer * c.inner);
      EXPECT_LE(test::max_scaled_error(dx, dxr, 1e-5, 1e-4), 1.0) << where;
      EXPECT_LE(test::max_scaled_error(dr, drr, 1e-6, 1e-6), 1.0) << where;
      EXPECT_LE(test::max_scaled_error(dg, dgr, 1e-6 * n, 1e-5), 1.0) << where;
      EXPECT_LE(test::max_scaled_error(db, dbr, 1e-6 * n, 1e-5), 1.0) << where;
    }
}

// The backward that recomputes the mask from x gives the bits of the one that read the stored y.
TEST(BnRelu, RecomputedMaskBackwardEqualsStoredOutputBackward) {
  Rng rng(4);
  for (const Case& c : kCases)
    for (bool batch_stats : {true, false}) {
      Data t = make(c, rng, 0.0f);
      const BnDims d = dims(c);
      Tensor y = Tensor::empty(t.x.shape()), sc = Tensor::empty({c.C}), sh = Tensor::empty({c.C});
      bn_relu_forward_batch(y.data(), t.mean.data(), t.var.data(), t.invstd.data(), t.x.data(), nullptr,
                            t.gamma.data(), t.beta.data(), 1e-5f, d);
      bn_relu_scale_shift(sc.data(), sh.data(), t.mean.data(), t.invstd.data(), t.gamma.data(), t.beta.data(), c.C);
      Tensor dx = Tensor::zeros(t.x.shape()), dg = Tensor::zeros({c.C}), db = Tensor::zeros({c.C});
      Tensor dx2 = dx.clone(), dg2 = dg.clone(), db2 = db.clone();
      bn_relu_backward(dx.data(), nullptr, dg.data(), db.data(), t.dy.data(), y.data(), t.x.data(), t.mean.data(),
                       t.invstd.data(), t.gamma.data(), d, batch_stats);
      bn_relu_backward_recompute(dx2.data(), dg2.data(), db2.data(), t.dy.data(), t.x.data(), t.mean.data(),
                                 t.invstd.data(), t.gamma.data(), sc.data(), sh.data(), d, batch_stats);
      EXPECT_TRUE(test::bitwise_equal(dx, dx2)) << c.outer << "x" << c.C << "x" << c.inner;
      EXPECT_TRUE(test::bitwise_equal(dg, dg2));
      EXPECT_TRUE(test::bitwise_equal(db, db2));
      Tensor inplace = t.dy.clone(), dg3 = Tensor::zeros({c.C}), db3 = Tensor::zeros({c.C});  // dx = dy: overwritten
      bn_relu_backward_recompute(inplace.data(), dg3.data(), db3.data(), inplace.data(), t.x.data(), t.mean.data(),
                                 t.invstd.data(), t.gamma.data(), sc.data(), sh.data(), d, batch_stats);
      EXPECT_TRUE(test::bitwise_equal(inplace, dx)) << "in place " << c.outer << "x" << c.C << "x" << c.inner;
      EXPECT_TRUE(test::bitwise_equal(dg3, dg));
    }
}

TEST(BnRelu, BitIdenticalAtOneAndTwoThreads) {
  Rng rng(3);
  for (const Case& c : {Case{1, 6, 3000}, Case{3, 5, 700}}) {
    Data t = make(c, rng, 0.5f);
    auto run = [&] {
      Tensor y = Tensor::empty(t.x.shape()), dx = Tensor::zeros(t.x.shape()), dr = Tensor::zeros(t.x.shape());
      Tensor dg = Tensor::zeros({c.C}), db = Tensor::zeros({c.C}), m = t.mean.clone(), v = t.var.clone(),
             is = t.invstd.clone();
      bn_relu_forward_batch(y.data(), m.data(), v.data(), is.data(), t.x.data(), t.r.data(), t.gamma.data(),
                            t.beta.data(), 1e-5f, dims(c));
      bn_relu_backward(dx.data(), dr.data(), dg.data(), db.data(), t.dy.data(), y.data(), t.x.data(), m.data(),
                       is.data(), t.gamma.data(), dims(c), true);
      return std::vector<Tensor>{y, dx, dr, dg, db, m, v};
    };
    auto one = test::at_threads(1, run), two = test::at_threads(2, run);
    for (size_t i = 0; i < one.size(); ++i) EXPECT_TRUE(test::bitwise_equal(one[i], two[i])) << "output " << i;
  }
}
