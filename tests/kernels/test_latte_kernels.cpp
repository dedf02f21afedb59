// Latte's kernels against hand-worked cases and their naive references: re-projection and
// range filter, per-voxel means of softmax and entropy (bit-identical at 1 and 2 threads),
// the per-class percentile filter, the exp(-entropy) fusion, and the ST-voxel consistency
// loss with its gradient against finite differences.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "kernels/latte/class_percentile.h"
#include "kernels/latte/entropy_fusion.h"
#include "kernels/latte/reproject.h"
#include "kernels/latte/voxel_average.h"
#include "kernels/latte/voxel_kl.h"
#include "tensor/error.h"
#include "tensor/random.h"
#include "tests/kernels/thread_counts.h"

using namespace comac;
using namespace comac::kernels;

namespace {
std::vector<float> random_probs(Rng& rng, int64_t n, int64_t K) {
  std::vector<float> p(static_cast<size_t>(n * K));
  for (int64_t i = 0; i < n; ++i) {
    double s = 0;
    for (int64_t k = 0; k < K; ++k) s += (p[i * K + k] = static_cast<float>(rng.uniform(0.01, 1.0)));
    for (int64_t k = 0; k < K; ++k) p[i * K + k] = static_cast<float>(p[i * K + k] / s);
  }
  return p;
}
}  // namespace

// A quarter turn about z and a shift of (1, 2, 3): (1, 0, 0) -> (0, 1, 0) + (1, 2, 3), at
// range sqrt(19) = 4.359.
TEST(LatteReproject, HandCaseAndRangeFilter) {
  const double T[12] = {0, -1, 0, 1, 1, 0, 0, 2, 0, 0, 1, 3};
  const float pts[8] = {1, 0, 0, 0.5f, 0, 0, -3, 0.5f};  // stride 4: intensity ignored
  float out[6];
  uint8_t keep[2];
  reproject_points(out, keep, pts, 2, 4, T, 4.4f);
  EXPECT_FLOAT_EQ(out[0], 1);
  EXPECT_FLOAT_EQ(out[1], 3);
  EXPECT_FLOAT_EQ(out[2], 3);
  EXPECT_FLOAT_EQ(out[3], 1);  // (0, 0, -3) -> (1, 2, 0), range sqrt(5)
  EXPECT_FLOAT_EQ(out[4], 2);
  EXPECT_FLOAT_EQ(out[5], 0);
  EXPECT_EQ(keep[0], 1);
  EXPECT_EQ(keep[1], 1);
  reproject_points(out, keep, pts, 2, 4, T, 4.3f);
  EXPECT_EQ(keep[0], 0);
  EXPECT_EQ(keep[1], 1);
}

TEST(LatteReproject, AgreesWithTheHomogeneousReference) {
  Rng rng(3);
  const int64_t n = 5000;
  std::vector<float> pts(static_cast<size_t>(n * 4));
  for (auto& v : pts) v = static_cast<float>(rng.uniform(-60, 60));
  const double a = 0.3;
  const double T[12] = {std::cos(a), -std::sin(a), 0, 4.5, std::sin(a), std::cos(a), 0, -2.25, 0, 0, 1, 0.1};
  std::vector<float> o1(static_cast<size_t>(n * 3)), o2(o1.size());
  std::vector<uint8_t> k1(static_cast<size_t>(n)), k2(k1.size());
  reproject_points(o1.data(), k1.data(), pts.data(), n, 4, T, 40.0f);
  reproject_points_reference(o2.data(), k2.data(), pts.data(), n, 4, T, 40.0f);
  int64_t kept = 0;
  for (int64_t i = 0; i < n * 3; ++i) ASSERT_NEAR(o1[i], o2[i], 1e-5f * (1 + std::fabs(o2[i]))) << i;
  for (int64_t i = 0; i < n; ++i) {
    ASSERT_EQ(k1[i], k2[i]) << i;
    kept += k1[i];
  }
  EXPECT_GT(kept, 0);
  EXPECT_LT(kept, n);
}

TEST(LatteVoxelAverage, EntropyHandCases) {
  const float p[12] = {0.25f, 0.25f, 0.25f, 0.25f, 1, 0, 0, 0, 0.5f, 0.5f, 0, 0};
  float h[3];
  normalized_entropy(h, p, 3, 4);
  EXPECT_NEAR(h[0], 1.0, 1e-6);
  EXPECT_NEAR(h[1], 0.0, 1e-6);
  EXPECT_NEAR(h[2], 0.5, 1e-6);  // log 2 / log 4
}

// Two confident points that disagree share voxel 0: their mean softmax is uniform, but their
// ST entropy (the mean of their entropies) is 0, not the entropy of the mean (1).
TEST(LatteVoxelAverage, MeanOfEntropiesHandCase) {
  const float p[8] = {1, 0, 0, 1, 0.5f, 0.5f, 0.9f, 0.1f};
  const int32_t pv[4] = {0, 0, 1, -1};
  float h[4];
  normalized_entropy(h, p, 4, 2);
  int32_t start[3], pts[3];
  voxel_point_lists(start, pts, pv, 4, 2);
  EXPECT_EQ(start[0], 0);
  EXPECT_EQ(start[1], 2);
  EXPECT_EQ(start[2], 3);
  float vp[4], ve[2];
  voxel_average(vp, ve, p, h, start, pts, 2, 2);
  EXPECT_FLOAT_EQ(vp[0], 0.5f);
  EXPECT_FLOAT_EQ(vp[1], 0.5f);
  EXPECT_NEAR(ve[0], 0.0, 1e-6);
  EXPECT_NEAR(ve[1], 1.0, 1e-6);
}

TEST(LatteVoxelAverage, BitIdenticalToTheReferenceAtAnyThreadCount) {
  Rng rng(5);
  const int64_t n = 40000, V = 3000, K = 11;
  std::vector<float> p = random_probs(rng, n, K), h(static_cast<size_t>(n));
  std::vector<int32_t> pv(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) pv[i] = i < V ? static_cast<int32_t>(i) : static_cast<int32_t>(rng.below(V + 1)) - 1;
  normalized_entropy(h.data(), p.data(), n, K);
  std::vector<int32_t> start(static_cast<size_t>(V + 1)), pts(static_cast<size_t>(n));
  voxel_point_lists(start.data(), pts.data(), pv.data(), n, V);
  std::vector<float> ref_p(static_cast<size_t>(V * K)), ref_e(static_cast<size_t>(V));
  voxel_average_reference(ref_p.data(), ref_e.data(), p.data(), h.data(), pv.data(), n, V, K);
  for (int threads : {1, 2}) {
    auto got = test::at_threads(threads, [&] {
      std::vector<float> vp(static_cast<size_t>(V * K)), ve(static_cast<size_t>(V));
      voxel_average(vp.data(), ve.data(), p.data(), h.data(), start.data(), pts.data(), V, K);
      return std::make_pair(vp, ve);
    });
    EXPECT_EQ(std::memcmp(got.first.data(), ref_p.data(), ref_p.size() * 4), 0) << threads;
    EXPECT_EQ(std::memcmp(got.second.data(), ref_e.data(), ref_e.size() * 4), 0) << threads;
  }
  const int32_t bad[2] = {0, 5};
  int32_t s2[3], p2[2];
  EXPECT_THROW(voxel_point_lists(s2, p2, bad, 2, 2), Error);
}

// Class 0 holds entropies 0.1 .. 0.5: the 0.9-quantile sits at position 3.6, 0.4 + 0.6 * 0.1
// = 0.46, so the 0.5 voxel is dropped. Class 1 holds one voxel: its own threshold. Class 2
// holds none.
TEST(LattePercentile, HandCase) {
  const float e[6] = {0.3f, 0.5f, 0.1f, 0.7f, 0.4f, 0.2f};
  const int32_t cls[6] = {0, 0, 0, 1, 0, 0};
  uint8_t rel[6];
  double thr[3];
  class_percentile_filter(rel, thr, e, cls, 6, 3, 0.9);
  EXPECT_NEAR(thr[0], 0.46, 1e-7);
  EXPECT_NEAR(thr[1], 0.7, 1e-7);
  EXPECT_TRUE(std::isnan(thr[2]));
  const uint8_t want[6] = {1, 0, 1, 1, 1, 1};
  for (int v = 0; v < 6; ++v) EXPECT_EQ(rel[v], want[v]) << v;
  const int32_t bad_cls[1] = {3};
  EXPECT_THROW(class_percentile_filter(rel, thr, e, bad_cls, 1, 3, 0.9), Error);
  const float nan_e[1] = {NAN};
  EXPECT_THROW(class_percentile_filter(rel, thr, nan_e, cls, 1, 3, 0.9), Error);
  EXPECT_THROW(class_percentile_filter(rel, thr, e, cls, 6, 3, 1.5), Error);
}

TEST(LattePercentile, AgreesWithTheSortingReference) {
  Rng rng(7);
  const int64_t V = 20000, K = 11;
  std::vector<float> e(static_cast<size_t>(V));
  std::vector<int32_t> cls(static_cast<size_t>(V));
  for (int64_t v = 0; v < V; ++v) {
    e[v] = static_cast<float>(rng.uniform());
    cls[v] = static_cast<int32_t>(rng.below(K - 1));  // the last class empty
  }
  for (double q : {0.0, 0.5, 0.9, 1.0}) {
    std::vector<uint8_t> r1(static_cast<size_t>(V)), r2(r1.size());
    double t1[11], t2[11];
    class_percentile_filter(r1.data(), t1, e.data(), cls.data(), V, K, q);
    class_percentile_filter_reference(r2.data(), t2, e.data(), cls.data(), V, K, q);
    for (int64_t k = 0; k < K - 1; ++k) EXPECT_EQ(t1[k], t2[k]) << q << " " << k;
    EXPECT_TRUE(std::isnan(t1[K - 1]));
    EXPECT_EQ(r1, r2) << q;
  }
}

// e2 = 0, e3 = 1: weights 1 and 1/e, so the 2D share is 1 / (1 + 1/e) = 0.7311.
TEST(LatteFusion, HandCaseReferenceAndNoCamera) {
  const float p2[2] = {1, 0}, p3[2] = {0, 1}, e2[1] = {0}, e3[1] = {1};
  float f[2];
  entropy_fusion(f, p2, e2, p3, e3, 1, 2);
  EXPECT_NEAR(f[0], 1.0 / (1.0 + std::exp(-1.0)), 1e-6);
  EXPECT_NEAR(f[1], 1.0 - 1.0 / (1.0 + std::exp(-1.0)), 1e-6);
  entropy_fusion(f, nullptr, nullptr, p3, e3, 1, 2);
  EXPECT_EQ(f[0], 0.0f);
  EXPECT_EQ(f[1], 1.0f);
  Rng rng(9);
  const int64_t n = 3000, K = 11;
  std::vector<float> a = random_probs(rng, n, K), b = random_probs(rng, n, K), ea(static_cast<size_t>(n)),
                     eb(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) ea[i] = static_cast<float>(rng.uniform()), eb[i] = static_cast<float>(rng.uniform());
  std::vector<float> got(static_cast<size_t>(n * K)), ref(got.size());
  entropy_fusion(got.data(), a.data(), ea.data(), b.data(), eb.data(), n, K);
  entropy_fusion_reference(ref.data(), a.data(), ea.data(), b.data(), eb.data(), n, K);
  for (int64_t i = 0; i < n * K; ++i) ASSERT_NEAR(got[i], ref[i], 1e-6) << i;
}

TEST(LatteFusion, StEntropyFallsBackToThePointWhereTheVoxelIsUnreliable) {
  const float pe[3] = {0.9f, 0.8f, 0.7f}, ve[2] = {0.1f, 0.2f};
  const int32_t pv[3] = {0, 1, -1};
  const uint8_t rel[2] = {1, 0};
  float out[3];
  st_point_entropy(out, pe, pv, ve, rel, 3);
  EXPECT_EQ(out[0], 0.1f);  // reliable voxel
  EXPECT_EQ(out[1], 0.8f);  // unreliable voxel: the point's own
  EXPECT_EQ(out[2], 0.7f);  // out of range
}

// Voxel 0 holds points 0 and 2 (softmax (0.5, 0.5) and (0.7, 0.3): s = (0.6, 0.4)); q = (1, 0),
// w = 0.5; voxel 1 holds point 1 with s = q: no loss. L = (0.5 * -log 0.6 + 0) / 2.
TEST(LatteConsistency, HandCaseAndGradientByFiniteDifferences) {
  std::vector<float> p = {0.5f, 0.5f, 0.2f, 0.8f, 0.7f, 0.3f};
  const int32_t start[3] = {0, 2, 3}, pts[3] = {0, 2, 1};
  const float q[4] = {1, 0, 0.2f, 0.8f}, w[2] = {0.5f, 1.0f};
  float s[4];
  const double L = voxel_kl_forward(s, p.data(), start, pts, q, w, 2, 2);
  EXPECT_NEAR(L, 0.5 * -std::log(0.6) / 2, 1e-6);
  EXPECT_NEAR(s[0], 0.6, 1e-7);
  std::vector<float> dp(6, 0.0f);
  voxel_kl_backward(dp.data(), 2.0f, s, start, pts, q, w, 2, 2);
  for (int j = 0; j < 6; ++j) {
    const float h = 1e-3f;
    std::vector<float> up = p, dn = p;
    up[j] += h;
    dn[j] -= h;
    float sc[4];
    const double num = 2.0 * (voxel_kl_forward(sc, up.data(), start, pts, q, w, 2, 2) -
                              voxel_kl_forward(sc, dn.data(), start, pts, q, w, 2, 2)) / (2 * h);
    EXPECT_NEAR(dp[j], num, 2e-3) << j;
  }
  float none[1];
  EXPECT_EQ(voxel_kl_forward(none, p.data(), start, pts, q, w, 0, 2), 0.0);
}
