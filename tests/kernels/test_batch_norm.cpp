#include <gtest/gtest.h>

#include <cmath>

#include "kernels/batch_norm.h"
#include "tensor/threads.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::kernels;

namespace {
struct Case {
  int64_t outer, C, inner;
};
}  // namespace

// Fast kernels against the double references, in both layouts, around the 512-row chunk.
TEST(BatchNorm, StatsAndBackwardMatchReference) {
  Rng rng(4);
  for (Case cs : {Case{1, 1, 1}, Case{3, 5, 1}, Case{511, 16, 1}, Case{512, 16, 1}, Case{513, 7, 1},
                  Case{2000, 64, 1}, Case{1, 3, 17}, Case{2, 4, 64}, Case{3, 8, 151 * 3}}) {
    BnDims d{cs.outer, cs.C, cs.inner};
    const int64_t n = cs.outer * cs.C * cs.inner;
    Tensor x = test::random_tensor({n}, rng, -3, 5), dy = test::random_tensor({n}, rng);
    Tensor gamma = test::random_tensor({cs.C}, rng, 0.5f, 2.0f);
    Tensor m = Tensor::empty({cs.C}), v = Tensor::empty({cs.C}), mr = Tensor::empty({cs.C}), vr = Tensor::empty({cs.C});
    batch_norm_stats(m.data(), v.data(), x.data(), d);
    batch_norm_stats_reference(mr.data(), vr.data(), x.data(), d);
    ASSERT_LE(test::max_scaled_error(m, mr, 1e-5, 1e-5), 1.0);
    ASSERT_LE(test::max_scaled_error(v, vr, 1e-5, 1e-4), 1.0);
    Tensor invstd = Tensor::empty({cs.C});
    for (int64_t c = 0; c < cs.C; ++c) invstd[c] = 1.0f / std::sqrt(vr[c] + 1e-5f);
    for (bool bs : {true, false}) {
      Tensor dx = Tensor::full({n}, 0.5f), dxr = dx.clone();  // accumulation onto existing values
      Tensor dg = Tensor::zeros({cs.C}), dgr = dg.clone(), db = dg.clone(), dbr = dg.clone();
      batch_norm_backward(dx.data(), dg.data(), db.data(), dy.data(), x.data(), mr.data(), invstd.data(),
                          gamma.data(), d, bs);
      batch_norm_backward_reference(dxr.data(), dgr.data(), dbr.data(), dy.data(), x.data(), mr.data(),
                                    invstd.data(), gamma.data(), d, bs);
      ASSERT_LE(test::max_scaled_error(dx, dxr, 1e-4, 1e-3), 1.0) << cs.outer << "x" << cs.C << "x" << cs.inner;
      ASSERT_LE(test::max_scaled_error(dg, dgr, 1e-4, 1e-4), 1.0);
      ASSERT_LE(test::max_scaled_error(db, dbr, 1e-4, 1e-4), 1.0);
    }
  }
}

TEST(BatchNorm, BitIdenticalAcrossThreadCounts) {
  Rng rng(9);
  BnDims d{3000, 32, 1};
  Tensor x = test::random_tensor({3000 * 32}, rng), dy = test::random_tensor({3000 * 32}, rng);
  Tensor out[2];
  for (int t = 1; t <= 2; ++t) {
    set_num_threads(t);
    Tensor m = Tensor::empty({32}), v = Tensor::empty({32});
    batch_norm_stats(m.data(), v.data(), x.data(), d);
    Tensor dx = Tensor::zeros({3000 * 32});
    batch_norm_backward(dx.data(), nullptr, nullptr, dy.data(), x.data(), m.data(), v.data(), nullptr, d, true);
    out[t - 1] = dx;
  }
  set_num_threads(2);
  EXPECT_TRUE(test::bitwise_equal(out[0], out[1]));
}

TEST(BatchNorm, RunningUpdateFollowsPyTorchConvention) {
  float rm[1] = {1.0f}, rv[1] = {2.0f}, m[1] = {3.0f}, v[1] = {4.0f};
  batch_norm_update_running(rm, rv, m, v, 1, 5, 0.1f);
  EXPECT_FLOAT_EQ(rm[0], 0.9f * 1.0f + 0.1f * 3.0f);
  EXPECT_FLOAT_EQ(rv[0], 0.9f * 2.0f + 0.1f * 4.0f * 5.0f / 4.0f);
}
