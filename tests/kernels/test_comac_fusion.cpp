#include <gtest/gtest.h>

#include "kernels/comac/fusion.h"

using namespace comac::kernels;

// Hand-computed cases of eq. 7-9 for two points, three classes.
TEST(ComacFusion, ImpaAndXmpfHandCases) {
  const float p[6] = {0.6f, 0.3f, 0.1f, 0.2f, 0.5f, 0.3f};
  const float pa[6] = {0.2f, 0.7f, 0.1f, 0.1f, 0.8f, 0.1f};
  const float w[2] = {0.5f, 0.2f}, wa[2] = {0.25f, 0.6f};
  const int32_t k[2] = {0, 1}, ka[2] = {1, 1};  // point 0 disagrees, point 1 agrees
  float ph[6], wh[2];
  impa_fuse(ph, wh, p, pa, w, wa, k, ka, 2, 3, ImpaMode::Weighted);
  // point 0: (0.5 p + 0.25 pa) / 0.75
  EXPECT_NEAR(ph[0], (0.5f * 0.6f + 0.25f * 0.2f) / 0.75f, 1e-6);
  EXPECT_NEAR(ph[1], (0.5f * 0.3f + 0.25f * 0.7f) / 0.75f, 1e-6);
  EXPECT_NEAR(wh[0], 0.5f, 1e-7);  // k != k~: max
  EXPECT_NEAR(ph[4], (0.2f * 0.5f + 0.6f * 0.8f) / 0.8f, 1e-6);
  EXPECT_NEAR(wh[1], 0.8f, 1e-6);  // k == k~: sum
  impa_fuse(ph, wh, p, pa, w, wa, k, ka, 2, 3, ImpaMode::PlainAverage);
  EXPECT_NEAR(ph[0], 0.4f, 1e-6);
  EXPECT_NEAR(wh[1], 0.8f, 1e-6);
  impa_fuse(ph, wh, p, pa, w, wa, k, ka, 2, 3, ImpaMode::RawOnly);
  EXPECT_EQ(ph[2], p[2]);
  EXPECT_EQ(wh[0], w[0]);
  impa_fuse(ph, wh, p, pa, w, wa, k, ka, 2, 3, ImpaMode::AugOnly);
  EXPECT_EQ(ph[5], pa[5]);
  EXPECT_EQ(wh[1], wa[1]);

  const float p2[3] = {0.9f, 0.05f, 0.05f}, p3[3] = {0.1f, 0.8f, 0.1f};
  const float w2[1] = {0.3f}, w3[1] = {0.9f};
  float xm[3];
  xmpf_fuse(xm, p2, w2, p3, w3, 1, 3, false);
  EXPECT_NEAR(xm[0], (0.3f * 0.9f + 0.9f * 0.1f) / 1.2f, 1e-6);
  EXPECT_NEAR(xm[1], (0.3f * 0.05f + 0.9f * 0.8f) / 1.2f, 1e-6);
  xmpf_fuse(xm, p2, w2, p3, w3, 1, 3, true);
  EXPECT_NEAR(xm[0], 0.5f, 1e-6);
  xmpf_fuse(xm, nullptr, nullptr, p3, w3, 1, 3, false);  // no camera: 3D alone
  EXPECT_EQ(xm[1], p3[1]);
}
