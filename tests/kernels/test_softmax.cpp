#include <gtest/gtest.h>

#include <cmath>

#include "kernels/softmax.h"
#include "tensor/tensor.h"
#include "tests/kernels/thread_counts.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::kernels;

namespace {
IntTensor random_labels(int64_t N, int64_t C, Rng& rng, double ignore_rate) {
  IntTensor y = IntTensor::empty({N});
  for (int64_t i = 0; i < N; ++i)
    y[i] = rng.uniform() < ignore_rate ? kIgnoreIndex : static_cast<int32_t>(rng.below(C));
  return y;
}
// Probabilities per row, some entries exactly 0 (the 0 log 0 terms).
Tensor random_probs(int64_t N, int64_t C, Rng& rng) {
  Tensor p = Tensor::empty({N, C});
  for (int64_t i = 0; i < N; ++i) {
    double s = 0;
    for (int64_t c = 0; c < C; ++c) s += (p[i * C + c] = (C > 1 && rng.uniform() < 0.2f) ? 0.0f : rng.uniform());
    for (int64_t c = 0; c < C; ++c) p[i * C + c] = s > 0 ? static_cast<float>(p[i * C + c] / s) : 1.0f / C;
  }
  return p;
}
bool any_nan(const Tensor& t) {
  for (int64_t i = 0; i < t.numel(); ++i)
    if (std::isnan(t[i])) return true;
  return false;
}
}  // namespace

// Every fast kernel against its double reference, over row counts around the 256-row chunk,
// class counts from 1 to 64, ordinary logits and logits of magnitude 1e4.
TEST(Softmax, FastMatchesReferenceIncludingHugeLogits) {
  Rng rng(1);
  for (float mag : {5.0f, 1e4f})
    for (int64_t N : {1, 7, 255, 256, 257, 1000})
      for (int64_t C : {1, 2, 11, 20, 64}) {
        const std::string where = str("N ", N, " C ", C, " |z| ", mag);
        Tensor z = test::random_tensor({N, C}, rng, -mag, mag);
        Tensor g = test::random_tensor({N, C}, rng), gr = test::random_tensor({N}, rng);
        const double at = 1e-5, rt = 1e-4;
        // softmax, log-softmax
        Tensor p = Tensor::empty({N, C}), pr = p.clone(), ls = p.clone(), lsr = p.clone();
        softmax_forward(p.data(), z.data(), N, C);
        softmax_forward_reference(pr.data(), z.data(), N, C);
        ASSERT_LE(test::max_scaled_error(p, pr, 1e-6, rt), 1.0) << where;
        log_softmax_forward(ls.data(), z.data(), N, C);
        log_softmax_forward_reference(lsr.data(), z.data(), N, C);
        ASSERT_LE(test::max_scaled_error(ls, lsr, 1e-5, 1e-5), 1.0) << where;
        Tensor dz = Tensor::full({N, C}, 0.25f), dzr = dz.clone();
        softmax_backward(dz.data(), p.data(), g.data(), N, C);
        softmax_backward_reference(dzr.data(), z.data(), g.data(), N, C);
        ASSERT_LE(test::max_scaled_error(dz, dzr, at, rt), 1.0) << where;
        dz.fill(0.25f), dzr.fill(0.25f);
        log_softmax_backward(dz.data(), ls.data(), g.data(), N, C);
        log_softmax_backward_reference(dzr.data(), z.data(), g.data(), N, C);
        ASSERT_LE(test::max_scaled_error(dz, dzr, at, rt), 1.0) << where;
        // cross-entropy, with and without class weights
        IntTensor y = random_labels(N, C, rng, 0.3);
        Tensor w = test::random_tensor({C}, rng, 0.1f, 3.0f), stats = Tensor::empty({N, 2});
        for (const float* wp : {static_cast<const float*>(nullptr), static_cast<const float*>(w.data())}) {
          float loss;
          double tw;
          cross_entropy_forward(&loss, stats.data(), &tw, z.data(), y.data(), wp, N, C);
          const float lr = cross_entropy_forward_reference(z.data(), y.data(), wp, N, C);
          ASSERT_NEAR(loss, lr, 1e-5 + 1e-5 * std::fabs(lr)) << where;
          dz.zero(), dzr.zero();
          cross_entropy_backward(dz.data(), 0.7f, z.data(), stats.data(), y.data(), wp, tw, N, C);
          cross_entropy_backward_reference(dzr.data(), 0.7f, z.data(), y.data(), wp, N, C);
          ASSERT_LE(test::max_scaled_error(dz, dzr, 1e-7, rt), 1.0) << where;
        }
        // per-row losses
        Tensor q = random_probs(N, C, rng), out = Tensor::empty({N}), outr = out.clone();
        soft_cross_entropy_forward(out.data(), stats.data(), z.data(), q.data(), N, C);
        soft_cross_entropy_forward_reference(outr.data(), z.data(), q.data(), N, C);
        ASSERT_LE(test::max_scaled_error(out, outr, 1e-5, rt), 1.0) << where;
        dz.zero(), dzr.zero();
        soft_cross_entropy_backward(dz.data(), gr.data(), z.data(), stats.data(), q.data(), N, C);
        soft_cross_entropy_backward_reference(dzr.data(), gr.data(), z.data(), q.data(), N, C);
        ASSERT_LE(test::max_scaled_error(dz, dzr, at, rt), 1.0) << where;
        entropy_forward(out.data(), stats.data(), z.data(), N, C);
        entropy_forward_reference(outr.data(), z.data(), N, C);
        ASSERT_LE(test::max_scaled_error(out, outr, 1e-5, rt), 1.0) << where;
        dz.zero(), dzr.zero();
        entropy_backward(dz.data(), gr.data(), z.data(), stats.data(), out.data(), N, C);
        entropy_backward_reference(dzr.data(), gr.data(), z.data(), N, C);
        ASSERT_LE(test::max_scaled_error(dz, dzr, at, rt), 1.0) << where;
        kl_div_forward(out.data(), stats.data(), z.data(), q.data(), N, C);
        kl_div_forward_reference(outr.data(), z.data(), q.data(), N, C);
        ASSERT_LE(test::max_scaled_error(out, outr, 1e-5, rt), 1.0) << where;
        dz.zero(), dzr.zero();
        kl_div_backward(dz.data(), gr.data(), z.data(), stats.data(), q.data(), N, C);
        kl_div_backward_reference(dzr.data(), gr.data(), z.data(), q.data(), N, C);
        ASSERT_LE(test::max_scaled_error(dz, dzr, at, rt), 1.0) << where;
      }
}

// CE of [0, ln 3]: softmax = [1/4, 3/4]. Class 1 costs ln(4/3), class 0 ln 4. With weights
// [2, 1] the mean is (1 * ln(4/3) + 2 * ln 4) / (1 + 2); the ignored row, though NaN, counts nothing.
TEST(CrossEntropy, HandComputedWeightedWithIgnoredRow) {
  const float l3 = std::log(3.0f);
  float z[6] = {0.0f, l3, 0.0f, l3, NAN, 1.0f}, w[2] = {2.0f, 1.0f}, stats[6], loss;
  int32_t y[3] = {1, 0, kIgnoreIndex};
  double tw;
  cross_entropy_forward(&loss, stats, &tw, z, y, nullptr, 3, 2);
  EXPECT_NEAR(loss, (std::log(4.0 / 3.0) + std::log(4.0)) / 2.0, 1e-6);
  cross_entropy_forward(&loss, stats, &tw, z, y, w, 3, 2);
  EXPECT_DOUBLE_EQ(tw, 3.0);
  EXPECT_NEAR(loss, (std::log(4.0 / 3.0) + 2.0 * std::log(4.0)) / 3.0, 1e-6);
  float dz[6] = {};
  cross_entropy_backward(dz, 1.0f, z, stats, y, w, tw, 3, 2);
  // row 0: w 1 / 3 * ([1/4, 3/4] - [0, 1]); row 1: w 2 / 3 * ([1/4, 3/4] - [1, 0]); row 2: 0
  EXPECT_NEAR(dz[0], 0.25 / 3, 1e-6);
  EXPECT_NEAR(dz[1], -0.25 / 3, 1e-6);
  EXPECT_NEAR(dz[2], 2.0 * -0.75 / 3, 1e-6);
  EXPECT_NEAR(dz[3], 2.0 * 0.75 / 3, 1e-6);
  EXPECT_EQ(dz[4], 0.0f);
  EXPECT_EQ(dz[5], 0.0f);
}

// Logits of 1e4 with a gap of ln 3: shift invariance gives the same loss as [0, ln 3].
TEST(CrossEntropy, HugeLogitsStayFiniteAndExact) {
  const float big = 1e4f;
  float z[4] = {big, big + std::log(3.0f), -big, big}, stats[4], loss;
  int32_t y[2] = {1, 0};
  double tw;
  cross_entropy_forward(&loss, stats, &tw, z, y, nullptr, 2, 2);
  // row 0: ln(4/3) up to the float spacing at 1e4 (~1e-3); row 1: log(1 + e^{2e4}) = 2e4.
  const double want = (std::log(1.0 + std::exp(-(z[1] - z[0]))) + 2e4) / 2.0;
  EXPECT_TRUE(std::isfinite(loss));
  EXPECT_NEAR(loss, want, 1e-3);
  float dz[4] = {}, dzr[4] = {};
  cross_entropy_backward(dz, 1.0f, z, stats, y, nullptr, tw, 2, 2);
  cross_entropy_backward_reference(dzr, 1.0f, z, y, nullptr, 2, 2);
  for (int i = 0; i < 4; ++i) {
    EXPECT_TRUE(std::isfinite(dz[i]));
    EXPECT_NEAR(dz[i], dzr[i], 1e-6);
  }
  EXPECT_NEAR(dz[2], -0.5, 1e-6);  // row 1 is certain of the wrong class: gradient -1 / N
}

TEST(CrossEntropy, AllIgnoredGivesZeroLossAndZeroGradient) {
  float z[6] = {1, 2, NAN, 4, 5, 6}, stats[6], loss = -1.0f, dz[6] = {};
  int32_t y[3] = {kIgnoreIndex, kIgnoreIndex, kIgnoreIndex};
  double tw = -1;
  cross_entropy_forward(&loss, stats, &tw, z, y, nullptr, 3, 2);
  EXPECT_EQ(loss, 0.0f);
  EXPECT_EQ(tw, 0.0);
  cross_entropy_backward(dz, 1.0f, z, stats, y, nullptr, tw, 3, 2);
  for (float v : dz) EXPECT_EQ(v, 0.0f);
  cross_entropy_forward(&loss, stats, &tw, z, y, nullptr, 0, 2);  // an empty batch, too
  EXPECT_EQ(loss, 0.0f);
}

// A NaN logit in a counted row reaches every loss, so the caller's non-finite guard sees it.
TEST(Softmax, NaNLogitsPropagate) {
  const int64_t N = 3, C = 4;
  Tensor z = Tensor::zeros({N, C});
  z[1 * C + 2] = NAN;
  Tensor out = Tensor::empty({N}), stats = Tensor::empty({N, 2}), p = Tensor::empty({N, C});
  softmax_forward(p.data(), z.data(), N, C);
  for (int c = 0; c < C; ++c) EXPECT_TRUE(std::isnan(p[C + c]));
  EXPECT_FALSE(std::isnan(p[0]));
  log_softmax_forward(p.data(), z.data(), N, C);
  EXPECT_TRUE(std::isnan(p[C]));
  int32_t y[3] = {0, 1, 2};
  float loss;
  double tw;
  cross_entropy_forward(&loss, stats.data(), &tw, z.data(), y, nullptr, N, C);
  EXPECT_TRUE(std::isnan(loss));
  entropy_forward(out.data(), stats.data(), z.data(), N, C);
  EXPECT_TRUE(std::isnan(out[1]));
  Tensor q = Tensor::full({N, C}, 0.25f);
  kl_div_forward(out.data(), stats.data(), z.data(), q.data(), N, C);
  EXPECT_TRUE(std::isnan(out[1]));
  soft_cross_entropy_forward(out.data(), stats.data(), z.data(), q.data(), N, C);
  EXPECT_TRUE(std::isnan(out[1]));
  // A NaN in the target probabilities is not hidden by the 0 log 0 rule either.
  Tensor z0 = Tensor::zeros({N, C});
  q[0] = NAN;
  kl_div_forward(out.data(), stats.data(), z0.data(), q.data(), N, C);
  EXPECT_TRUE(std::isnan(out[0]));
  EXPECT_FALSE(any_nan(out.slice(1, N)));
}

TEST(Softmax, HandComputedEntropyAndKl) {
  float z[4] = {0, 0, 0, 0}, stats[2], h;
  entropy_forward(&h, stats, z, 1, 4);
  EXPECT_NEAR(h, std::log(4.0), 1e-6);
  float z3[3] = {0, 0, 0}, p[3] = {0.5f, 0.5f, 0.0f}, kl;
  kl_div_forward(&kl, stats, z3, p, 1, 3);  // 2 * 0.5 * ln(0.5 / (1/3)); the 0 term counts 0
  EXPECT_NEAR(kl, std::log(1.5), 1e-6);
  // A one-hot target makes soft CE the hard CE.
  float zz[3] = {0.3f, -1.0f, 2.0f}, onehot[3] = {0, 0, 1}, sce, ce;
  soft_cross_entropy_forward(&sce, stats, zz, onehot, 1, 3);
  int32_t y = 2;
  double tw;
  cross_entropy_forward(&ce, stats, &tw, zz, &y, nullptr, 1, 3);
  EXPECT_NEAR(sce, ce, 1e-6);
}

TEST(CrossEntropy, BadLabelsAndWeightsAreErrorsNamingThem) {
  float z[4] = {}, stats[4], loss, w[2] = {1.0f, -1.0f};
  int32_t y[2] = {0, 2};
  double tw;
  try {
    cross_entropy_forward(&loss, stats, &tw, z, y, nullptr, 2, 2);
    FAIL() << "label 2 of 2 classes was accepted";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("label[1] = 2"), std::string::npos) << m;
    EXPECT_NE(m.find("[0, 2)"), std::string::npos) << m;
  }
  y[1] = -1;  // -1 is not the ignore index
  EXPECT_THROW(cross_entropy_forward(&loss, stats, &tw, z, y, nullptr, 2, 2), Error);
  y[1] = 1;
  EXPECT_THROW(cross_entropy_forward(&loss, stats, &tw, z, y, w, 2, 2), Error);
}

TEST(CrossEntropy, BitIdenticalAtOneAndTwoThreads) {
  Rng rng(9);
  const int64_t N = 20000, C = 11;
  Tensor z = test::random_tensor({N, C}, rng, -8, 8), w = test::random_tensor({C}, rng, 0.5f, 2.0f);
  IntTensor y = random_labels(N, C, rng, 0.2);
  auto run = [&]() {
    Tensor out = Tensor::empty({1}), stats = Tensor::empty({N, 2}), dz = Tensor::zeros({N, C});
    double tw;
    cross_entropy_forward(out.data(), stats.data(), &tw, z.data(), y.data(), w.data(), N, C);
    cross_entropy_backward(dz.data(), 1.0f, z.data(), stats.data(), y.data(), w.data(), tw, N, C);
    return std::pair{out, dz};
  };
  auto a = test::at_threads(1, run), b = test::at_threads(2, run);
  EXPECT_TRUE(test::bitwise_equal(a.first, b.first));
  EXPECT_TRUE(test::bitwise_equal(a.second, b.second));
}

// The double-sum variant (what the methods score and fuse) against the double reference: the
// float exp is its only rounding before the division, so it sits within a few float ulps of
// the exact softmax; it is the same at any thread count, and a NaN row stays NaN.
TEST(Softmax, DoubleSumVariantMatchesReference) {
  Rng rng(7);
  for (float mag : {5.0f, 1e4f})
    for (int64_t N : {0, 1, 257, 3000})
      for (int64_t C : {1, 11, 20}) {
        const std::string where = str("N ", N, " C ", C, " |z| ", mag);
        Tensor z = test::random_tensor({N, C}, rng, -mag, mag);
        Tensor pr = Tensor::empty({N, C});
        softmax_forward_reference(pr.data(), z.data(), N, C);
        auto run = [&] {
          Tensor p = Tensor::empty({N, C});
          softmax_forward_double_sum(p.data(), z.data(), N, C);
          return p;
        };
        Tensor p1 = test::at_threads(1, run), p2 = test::at_threads(2, run);
        ASSERT_LE(test::max_scaled_error(p1, pr, 1e-7, 1e-6), 1.0) << where;
        for (int64_t i = 0; i < p1.numel(); ++i) ASSERT_EQ(p1[i], p2[i]) << where << " element " << i;
      }
  Tensor z = Tensor::zeros({2, 3});
  z[4] = NAN;
  Tensor p = Tensor::empty({2, 3});
  softmax_forward_double_sum(p.data(), z.data(), 2, 3);
  for (int c = 0; c < 3; ++c) {
    EXPECT_FLOAT_EQ(p[c], 1.0f / 3.0f);
    EXPECT_TRUE(std::isnan(p[3 + c]));
  }
  EXPECT_THROW(softmax_forward_double_sum(p.data(), z.data(), 2, 0), Error);
}
