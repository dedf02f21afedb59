#include <gtest/gtest.h>

#include <cstring>

#include <cmath>

#include "kernels/comac/centroid_weight.h"
#include "kernels/comac/class_queues.h"
#include "kernels/comac/confident_select.h"
#include "kernels/comac/contrastive.h"
#include "kernels/fast_exp.h"
#include "kernels/normalize.h"
#include "tensor/threads.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::kernels;

namespace {
Tensor unit_rows(int64_t n, int64_t f, Rng& rng) {
  Tensor x = test::random_tensor({n, f}, rng), y = Tensor::empty({n, f}), nr = Tensor::empty({n});
  l2_normalize_forward(y.data(), nr.data(), x.data(), n, f);
  return y;
}
}  // namespace

TEST(CentroidWeight, MatchesReferenceAndHandCase) {
  // Hand case: z = (1, 0), centroids (1, 0) and (0, 1): w = e / (e + 1) at class 0.
  float z[2] = {1, 0}, mu[4] = {1, 0, 0, 1}, w[1];
  int32_t c0[1] = {0};
  centroid_weight_forward(w, z, mu, c0, 1, 2, 2);
  EXPECT_NEAR(w[0], std::exp(1.0) / (std::exp(1.0) + 1.0), 1e-6);
  Rng rng(3);
  for (int64_t n : {1, 511, 512, 513, 2000})
    for (int64_t f : {16, 64}) {
      Tensor zz = unit_rows(n, f, rng), cc = unit_rows(11, f, rng);
      IntTensor cls = IntTensor::empty({n});
      for (int64_t i = 0; i < n; ++i) cls[i] = static_cast<int32_t>(rng.below(11));
      Tensor a = Tensor::empty({n}), b = Tensor::empty({n});
      centroid_weight_forward(a.data(), zz.data(), cc.data(), cls.data(), n, f, 11);
      centroid_weight_reference(b.data(), zz.data(), cc.data(), cls.data(), n, f, 11);
      ASSERT_LE(test::max_scaled_error(a, b, 1e-6, 1e-5), 1.0) << n << " " << f;
    }
  int32_t bad[1] = {11};
  EXPECT_THROW(centroid_weight_forward(w, z, mu, bad, 1, 2, 2), Error);
}

TEST(CentroidWeight, TemperatureScalesTheSimilarities) {
  // Hand case at T = 0.5: w = e^2 / (e^2 + 1); T must be finite and > 0.
  float z[2] = {1, 0}, mu[4] = {1, 0, 0, 1}, w[1];
  int32_t c0[1] = {0};
  centroid_weight_forward(w, z, mu, c0, 1, 2, 2, 0.5f);
  EXPECT_NEAR(w[0], std::exp(2.0) / (std::exp(2.0) + 1.0), 1e-6);
  for (float t : {0.0f, -1.0f, std::nanf("")}) EXPECT_THROW(centroid_weight_forward(w, z, mu, c0, 1, 2, 2, t), Error);
  Rng rng(4);
  const int64_t n = 700, f = 16;
  Tensor zz = unit_rows(n, f, rng), cc = unit_rows(11, f, rng);
  IntTensor cls = IntTensor::empty({n});
  for (int64_t i = 0; i < n; ++i) cls[i] = static_cast<int32_t>(rng.below(11));
  for (float t : {0.05f, 0.3f, 2.0f}) {
    Tensor a = Tensor::empty({n}), b = Tensor::empty({n});
    centroid_weight_forward(a.data(), zz.data(), cc.data(), cls.data(), n, f, 11, t);
    centroid_weight_reference(b.data(), zz.data(), cc.data(), cls.data(), n, f, 11, t);
    ASSERT_LE(test::max_scaled_error(a, b, 1e-6, 1e-4), 1.0) << t;
  }
  // T = 1 is the unscaled kernel, bit for bit.
  Tensor one = Tensor::empty({n}), plain = Tensor::empty({n});
  centroid_weight_forward(one.data(), zz.data(), cc.data(), cls.data(), n, f, 11, 1.0f);
  centroid_weight_forward(plain.data(), zz.data(), cc.data(), cls.data(), n, f, 11);
  EXPECT_EQ(std::memcmp(one.data(), plain.data(), sizeof(float) * n), 0);
}

TEST(ConfidentSelect, MatchesReferenceWithTiesAndThresholds) {
  Rng rng(5);
  const int64_t K = 11;
  for (int64_t n : {0, 1, 50, 1000, 20000})
    for (float tau : {0.0f, 0.5f, 0.8f})
      for (bool req : {true, false})
        for (int64_t n_enq : {1, 7, 200}) {
          Tensor p = Tensor::empty({std::max<int64_t>(n, 1), K});
          for (int64_t i = 0; i < n; ++i) {
            // Quantised scores make many exact ties.
            double s = 0;
            for (int64_t c = 0; c < K; ++c) s += (p[i * K + c] = std::floor(rng.uniform() * 8) + (c == i % K ? 20 : 0));
            for (int64_t c = 0; c < K; ++c) p[i * K + c] /= static_cast<float>(s);
          }
          ConfidentSelectArgs args{.tau = tau, .n_enq = n_enq, .require_argmax = req};
          IntTensor i1 = IntTensor::empty({K, n_enq}), i2 = IntTensor::empty({K, n_enq});
          IntTensor c1 = IntTensor::empty({K}), c2 = IntTensor::empty({K});
          confident_select(i1.data(), c1.data(), p.data(), n, K, args);
          confident_select_reference(i2.data(), c2.data(), p.data(), n, K, args);
          for (int64_t j = 0; j < K * n_enq; ++j) ASSERT_EQ(i1[j], i2[j]) << n << " " << tau << " " << req;
          for (int64_t c = 0; c < K; ++c) ASSERT_EQ(c1[c], c2[c]);
        }
}

TEST(ClassQueues, FifoAndRunningMeanMatchRecount) {
  const int64_t K = 3, Nq = 5, F = 2;
  ClassQueues q(K, Nq, F);
  Tensor bank = Tensor::empty({K, Nq, F});
  for (int64_t i = 0; i < bank.numel(); ++i) bank[i] = static_cast<float>(i);
  q.init_from(bank);
  float rows[6] = {100, 101, 102, 103, 104, 105};
  q.enqueue(1, rows, 3);  // overwrites slots 0, 1, 2 of class 1
  EXPECT_EQ(q.features()[(1 * Nq + 0) * F], 100.0f);
  EXPECT_EQ(q.features()[(1 * Nq + 2) * F + 1], 105.0f);
  EXPECT_EQ(q.features()[(1 * Nq + 3) * F], 16.0f);  // untouched bank entry
  q.enqueue(1, rows, 3);  // wraps: slots 3, 4, 0
  EXPECT_EQ(q.heads()[1], 1);
  EXPECT_EQ(q.features()[(1 * Nq + 4) * F], 102.0f);
  // Running centroid equals the plain mean of what the queue holds.
  Rng rng(1);
  for (int it = 0; it < 200; ++it) {
    Tensor r = test::random_tensor({4, F}, rng);
    q.enqueue(it % K, r.data(), 1 + it % 4);
  }
  Tensor c = Tensor::empty({K, F});
  q.centroids(c.data());
  for (int64_t k = 0; k < K; ++k)
    for (int64_t j = 0; j < F; ++j) {
      double s = 0;
      for (int64_t r = 0; r < Nq; ++r) s += q.features()[(k * Nq + r) * F + j];
      EXPECT_NEAR(c[k * F + j], s / Nq, 1e-6);
    }
  EXPECT_THROW(q.enqueue(0, rows, Nq + 1), Error);
  EXPECT_THROW(q.enqueue(3, rows, 1), Error);
}

TEST(ClassQueues, RestoreDrawsDistinctBankRows) {
  const int64_t Nq = 64, F = 1;
  ClassQueues q(2, Nq, F);
  q.init_from(Tensor::zeros({2, Nq, F}));
  Tensor bank = Tensor::empty({Nq, F});
  for (int64_t i = 0; i < Nq; ++i) bank[i] = static_cast<float>(i + 1);
  Rng rng(2);
  q.restore(0, bank, 40, rng);
  std::vector<int> seen(Nq + 1, 0);
  for (int64_t r = 0; r < 40; ++r) seen[static_cast<int>(q.features()[r])]++;
  int distinct = 0;
  for (int v = 1; v <= Nq; ++v) {
    EXPECT_LE(seen[v], 1) << "drawn twice: " << v;
    distinct += seen[v];
  }
  EXPECT_EQ(distinct, 40);
  EXPECT_EQ(seen[0], 0);
}

TEST(Contrastive, FusedMatchesReferenceForEveryForm) {
  Rng rng(7);
  for (bool lr : {false, true})
    for (bool all : {false, true})
      for (bool mean : {false, true})
        for (float T : {1.0f, 0.1f})
          for (int64_t m : {1, 31, 32, 33, 70}) {
            const int64_t K = 4, Nq = 9, F = 5;
            Tensor a = unit_rows(m, F, rng), q = unit_rows(K * Nq, F, rng);
            IntTensor cls = IntTensor::empty({m});
            for (int64_t i = 0; i < m; ++i) cls[i] = static_cast<int32_t>(rng.below(K));
            ContrastiveArgs args{.log_ratio = lr, .temperature = T, .denominator_all = all, .mean_reduction = mean};
            Tensor g1 = Tensor::full({m, F}, 0.25f), g2 = g1.clone();
            double l1 = class_contrastive_forward_backward(g1.data(), 2.0f, a.data(), cls.data(), q.data(), m, F, K,
                                                           Nq, args);
            double l2 = class_contrastive_reference(g2.data(), 2.0f, a.data(), cls.data(), q.data(), m, F, K, Nq,
                                                    args);
            ASSERT_NEAR(l1, l2, 1e-5 * (1 + std::fabs(l2))) << lr << all << mean << T << m;
            ASSERT_LE(test::max_scaled_error(g1, g2, 1e-5, 1e-4), 1.0) << lr << all << mean << T << m;
          }
}

TEST(Contrastive, HandCaseAndThreadInvariance) {
  // K=2, Nq=1, F=1: anchor a=1 of class 0; q0 = 1 (positive), q1 = -1 (negative).
  float a[1] = {1}, q[2] = {1, -1};
  int32_t c[1] = {0};
  double printed = class_contrastive_forward_backward(nullptr, 1, a, c, q, 1, 1, 2, 1, {});
  EXPECT_NEAR(printed, -std::exp(1.0) / std::exp(-1.0), 1e-6);  // -e^2
  double logr = class_contrastive_forward_backward(nullptr, 1, a, c, q, 1, 1, 2, 1, {.log_ratio = true});
  EXPECT_NEAR(logr, -2.0, 1e-6);  // -(1 - (-1))
  Rng rng(9);
  const int64_t m = 100, K = 11, Nq = 64, F = 16;
  Tensor A = unit_rows(m, F, rng), Q = unit_rows(K * Nq, F, rng);
  IntTensor cls = IntTensor::empty({m});
  for (int64_t i = 0; i < m; ++i) cls[i] = static_cast<int32_t>(rng.below(K));
  Tensor g[2];
  double l[2];
  for (int t = 1; t <= 2; ++t) {
    set_num_threads(t);
    g[t - 1] = Tensor::zeros({m, F});
    l[t - 1] = class_contrastive_forward_backward(g[t - 1].data(), 1, A.data(), cls.data(), Q.data(), m, F, K, Nq, {});
  }
  set_num_threads(2);
  EXPECT_EQ(l[0], l[1]);
  EXPECT_TRUE(test::bitwise_equal(g[0], g[1]));
}

TEST(FastExp, RelativeErrorAndEdges) {
  double worst = 0;
  for (float x = -87.0f; x <= 88.0f; x += 0.001f) {
    double ref = std::exp(static_cast<double>(x));
    worst = std::max(worst, std::fabs(fast_exp(x) - ref) / ref);
  }
  EXPECT_LT(worst, 5e-7);
  EXPECT_EQ(fast_exp(-1000.0f), 0.0f);
  EXPECT_TRUE(std::isinf(fast_exp(1000.0f)));
  EXPECT_TRUE(std::isnan(fast_exp(NAN)));
  EXPECT_EQ(fast_exp(0.0f), 1.0f);
}
