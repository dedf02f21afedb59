// Hand-checked cases for the baselines' label and sample filters: Pslabel's per-class median
// confidence (with xMUDA's 0.9 cap), EATA's entropy / redundancy filters, weights and moving
// mean, and MMTTA's Inter-PR labels.
#include <gtest/gtest.h>

#include <cmath>

#include "comac/methods/common/pseudo_label.h"
#include "comac/methods/eata/eata_filters.h"
#include "comac/methods/mmtta/mmtta_labels.h"

using namespace comac;
using namespace comac::methods;

namespace {
// Rows of a 3-class probability matrix, each (class, confidence), the rest spread evenly.
Tensor probs_of(const std::vector<std::pair<int, float>>& rows) {
  Tensor p = Tensor::empty({static_cast<int64_t>(rows.size()), 3});
  for (size_t i = 0; i < rows.size(); ++i)
    for (int c = 0; c < 3; ++c)
      p[static_cast<int64_t>(i) * 3 + c] = c == rows[i].first ? rows[i].second : (1.0f - rows[i].second) / 2;
  return p;
}
}  // namespace

TEST(PslabelFilter, MedianPerPredictedClassWithTheLowerMiddleForEvenCounts) {
  // Class 0: confidences 0.5, 0.7, 0.6 -> median 0.6: 0.5 dropped, 0.6 kept (not below).
  // Class 1: 0.95, 0.4, 0.8, 0.9 -> lower median 0.8: 0.4 dropped; 0.8, 0.9, 0.95 kept.
  // Class 2: one point, 0.45 -> its own median: kept.
  Tensor p = probs_of({{0, 0.5f}, {1, 0.95f}, {0, 0.7f}, {1, 0.4f}, {2, 0.45f}, {1, 0.8f}, {0, 0.6f}, {1, 0.9f}});
  IntTensor y = median_filtered_labels(p, 1.0);
  const int32_t expect[] = {-100, 1, 0, -100, 2, 1, 0, 1};
  for (int i = 0; i < 8; ++i) EXPECT_EQ(y[i], expect[i]) << "point " << i;
}

TEST(PslabelFilter, CapLowersAHighMedian) {
  // Class 1 confidences 0.91, 0.95, 0.97: the median 0.95 is capped at 0.9, so all three stay;
  // with no cap 0.91 goes.
  Tensor p = probs_of({{1, 0.91f}, {1, 0.95f}, {1, 0.97f}});
  IntTensor capped = median_filtered_labels(p, 0.9), plain = median_filtered_labels(p, 1.0);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(capped[i], 1);
  EXPECT_EQ(plain[0], -100);
  EXPECT_EQ(plain[1], 1);
  EXPECT_EQ(plain[2], 1);
}

TEST(PslabelFilter, NanConfidenceGetsNoLabelAndNoSayInTheMedian) {
  Tensor p = probs_of({{0, 0.5f}, {0, 0.7f}, {0, 0.6f}});
  p[3] = NAN;  // point 1's first probability
  IntTensor y = median_filtered_labels(p, 1.0);
  EXPECT_EQ(y[1], -100);
  EXPECT_EQ(y[0], 0);  // median of {0.5, 0.6} (lower) = 0.5: kept
  EXPECT_EQ(y[2], 0);
}

TEST(PslabelFilter, CrossModalMeanAveragesAndFallsBackTo3D) {
  Tensor a = probs_of({{0, 0.9f}}), b = probs_of({{1, 0.6f}});
  Tensor m = cross_modal_mean(a, b);
  EXPECT_FLOAT_EQ(m[0], 0.5f * 0.9f + 0.5f * 0.2f);
  EXPECT_FLOAT_EQ(m[1], 0.5f * 0.05f + 0.5f * 0.6f);
  Tensor only = cross_modal_mean(Tensor(), b);
  EXPECT_EQ(only.data(), b.data());
}

TEST(EataFilter, EntropyThresholdThenRedundancyAndWeights) {
  // Four points, 2 classes; E0 = 0.5. Entropies 0.1, 0.7 (unreliable), 0.3, 0.5 (not < E0).
  const float h[] = {0.1f, 0.7f, 0.3f, 0.5f};
  const float p[] = {1, 0, 0.5f, 0.5f, 0, 1, 0.5f, 0.5f};
  EataSelection s;
  eata_select(s, h, p, 4, 2, nullptr, {.e0 = 0.5, .epsilon = 0.05});
  ASSERT_EQ(s.index.numel(), 2);  // no m yet: S2 = S1 = {0, 2}
  EXPECT_EQ(s.reliable, 2);
  EXPECT_EQ(s.index[0], 0);
  EXPECT_EQ(s.index[1], 2);
  EXPECT_NEAR(s.weight[0], std::exp(0.5 - 0.1), 1e-6);
  EXPECT_NEAR(s.weight[1], std::exp(0.5 - 0.3), 1e-6);
  // m = (1, 0): point 0 (p = (1, 0)) has cos 1 (redundant), point 2 (p = (0, 1)) cos 0 (kept).
  const float m[] = {1, 0};
  eata_select(s, h, p, 4, 2, m, {.e0 = 0.5, .epsilon = 0.05});
  EXPECT_EQ(s.reliable, 2);
  ASSERT_EQ(s.index.numel(), 1);
  EXPECT_EQ(s.index[0], 2);
  // A NaN entropy is never reliable.
  const float hn[] = {NAN, NAN, NAN, NAN};
  eata_select(s, hn, p, 4, 2, nullptr, {.e0 = 0.5, .epsilon = 0.05});
  EXPECT_EQ(s.index.numel(), 0);
}

TEST(EataFilter, MovingMeanStartsAtTheFirstMeanThenMovesByATenth) {
  const float p[] = {1, 0, 0, 1, 0.5f, 0.5f};
  IntTensor sel = IntTensor::empty({2});
  sel[0] = 0;
  sel[1] = 1;
  Tensor m;
  eata_update_mean(m, p, sel, 2);
  ASSERT_TRUE(m.defined());
  EXPECT_FLOAT_EQ(m[0], 0.5f);
  EXPECT_FLOAT_EQ(m[1], 0.5f);
  IntTensor one = IntTensor::empty({1});
  one[0] = 0;
  eata_update_mean(m, p, one, 2);
  EXPECT_FLOAT_EQ(m[0], 0.9f * 0.5f + 0.1f);
  EXPECT_FLOAT_EQ(m[1], 0.9f * 0.5f);
  eata_update_mean(m, p, IntTensor::empty({0}), 2);  // nothing selected: unchanged
  EXPECT_FLOAT_EQ(m[0], 0.9f * 0.5f + 0.1f);
}

TEST(MmttaLabels, InterPrWeightsTheMoreConsistentModalityAndIgnoresInconsistentPoints) {
  // Two classes. Point 0: the 2D fast and slow agree exactly (S huge) and favour class 0; the
  // 3D ones disagree and favour class 1: the 2D weight dominates -> 0. Point 1: both modalities
  // disagree strongly (S < 0.3) -> ignored.
  const float f2[] = {2, 0, 5, -5}, s2[] = {2, 0, -5, 5};
  const float f3[] = {0, 3, 5, -5}, s3[] = {1, 1, -5, 5};
  const float* zf[2] = {f2, f3};
  const float* zs[2] = {s2, s3};
  int32_t y[2];
  float S2[2], S3[2];
  float* so[2] = {S2, S3};
  mmtta_pseudo_labels(y, zf, zs, 2, 2, {}, so);
  EXPECT_EQ(y[0], 0);
  EXPECT_EQ(y[1], -100);
  // Point 0, 3D: p_fast = softmax(0, 3), p_slow = (0.5, 0.5); S = 0.5 (1/KL(s||f) + 1/KL(f||s)).
  const double a = 1 / (1 + std::exp(3.0)), b = 1 - a;
  const double kl_sf = 0.5 * std::log(0.5 / a) + 0.5 * std::log(0.5 / b);
  const double kl_fs = a * std::log(a / 0.5) + b * std::log(b / 0.5);
  EXPECT_NEAR(S3[0], 0.5 * (1 / (kl_sf + 1e-8) + 1 / (kl_fs + 1e-8)), 1e-4);
  EXPECT_NEAR(S2[0], 1e8, 1.0);  // identical: 1 / eps
  // Without the 2D modality the 3D alone decides: zbar = (0.5, 2) -> class 1.
  const float* zf1[2] = {nullptr, f3};
  const float* zs1[2] = {nullptr, s3};
  mmtta_pseudo_labels(y, zf1, zs1, 1, 2, {.ignore = 0.0});
  EXPECT_EQ(y[0], 1);
}
