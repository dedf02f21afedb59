#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "kernels/pool.h"
#include "tensor/tensor.h"
#include "tests/kernels/thread_counts.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::kernels;

namespace {
struct Geo {
  int64_t kh, kw, sh, sw, ph, pw;
};
// Values on a coarse grid so that windows hold ties: both kernels must apply the same rule.
Tensor coarse_random(const Shape& s, Rng& rng) {
  Tensor t = Tensor::empty(s);
  for (int64_t i = 0; i < t.numel(); ++i) t[i] = static_cast<float>(rng.below(5)) - 2.0f;
  return t;
}
bool same_ints(const IntTensor& a, const IntTensor& b) {
  return a.shape() == b.shape() && std::memcmp(a.data(), b.data(), sizeof(int32_t) * a.numel()) == 0;
}
}  // namespace

TEST(MaxPool, FastMatchesReferenceOverSizesAndGeometries) {
  Rng rng(11);
  const Geo geos[] = {{3, 3, 2, 2, 1, 1}, {2, 2, 2, 2, 0, 0}, {3, 3, 1, 1, 1, 1}, {1, 1, 1, 1, 0, 0},
                      {5, 5, 2, 2, 2, 2}, {3, 3, 3, 3, 0, 0}, {3, 2, 2, 1, 1, 1}, {2, 3, 1, 2, 0, 1}};
  for (const Geo& g : geos)
    for (int64_t H : {1, 2, 3, 7, 8, 64, 65})
      for (int64_t W : {1, 3, 7, 64, 65}) {
        PoolDims d{.N = 2, .C = H * W > 1000 ? 1 : 3, .H = H, .W = W, .kh = g.kh, .kw = g.kw, .sh = g.sh,
                   .sw = g.sw, .ph = g.ph, .pw = g.pw};
        if (H + 2 * g.ph < g.kh || W + 2 * g.pw < g.kw) continue;
        const int64_t Ho = d.out_h(), Wo = d.out_w();
        Tensor x = (H + W) % 2 ? coarse_random({d.N, d.C, H, W}, rng) : test::random_tensor({d.N, d.C, H, W}, rng);
        Tensor y = Tensor::empty({d.N, d.C, Ho, Wo}), yr = y.clone();
        IntTensor a = IntTensor::empty({d.N, d.C, Ho, Wo}), ar = a.clone();
        max_pool2d_forward(y.data(), a.data(), x.data(), d);
        max_pool2d_forward_reference(yr.data(), ar.data(), x.data(), d);
        const std::string where = str("k ", g.kh, "x", g.kw, " s ", g.sh, "x", g.sw, " p ", g.ph, "x", g.pw,
                                      " input ", H, "x", W);
        ASSERT_TRUE(test::bitwise_equal(y, yr)) << where;
        ASSERT_TRUE(same_ints(a, ar)) << where;
        Tensor yn = Tensor::empty(y.shape());  // inference path, no argmax
        max_pool2d_forward(yn.data(), nullptr, x.data(), d);
        ASSERT_TRUE(test::bitwise_equal(yn, yr)) << where << " (no argmax)";
        // The stored index points at the value that was output, inside the window.
        for (int64_t i = 0; i < a.numel(); ++i) {
          const int64_t pl = i / (Ho * Wo), oh = i / Wo % Ho, ow = i % Wo;
          const int64_t h = a[i] / W, w = a[i] % W;
          ASSERT_EQ(x[pl * H * W + a[i]], y[i]) << where;
          ASSERT_TRUE(h >= oh * g.sh - g.ph && h < oh * g.sh - g.ph + g.kh && w >= ow * g.sw - g.pw &&
                      w < ow * g.sw - g.pw + g.kw)
              << where;
        }
        Tensor dy = test::random_tensor(y.shape(), rng);
        Tensor dx = test::random_tensor(x.shape(), rng), dxr = dx.clone();  // accumulates onto values
        max_pool2d_backward(dx.data(), dy.data(), a.data(), d);
        max_pool2d_backward_reference(dxr.data(), dy.data(), a.data(), d);
        ASSERT_LE(test::max_scaled_error(dx, dxr, 1e-6, 1e-6), 1.0) << where;
      }
}

// Hand-computed: 4x4 ramp, ResNet's 3x3 / 2 / 1 gives a 2x2 output of the window maxima.
TEST(MaxPool, HandComputedResNetStem) {
  Tensor x = Tensor::empty({1, 1, 4, 4});
  for (int i = 0; i < 16; ++i) x[i] = static_cast<float>(i);
  PoolDims d{.N = 1, .C = 1, .H = 4, .W = 4};
  ASSERT_EQ(d.out_h(), 2);
  float y[4];
  int32_t a[4];
  max_pool2d_forward(y, a, x.data(), d);
  // windows rows/cols {-1..1} and {1..3}: maxima at (1,1)=5, (1,3)=7, (3,1)=13, (3,3)=15
  EXPECT_EQ(y[0], 5.0f);
  EXPECT_EQ(y[1], 7.0f);
  EXPECT_EQ(y[2], 13.0f);
  EXPECT_EQ(y[3], 15.0f);
  EXPECT_EQ(a[0], 5);
  EXPECT_EQ(a[3], 15);
  // Backward: overlapping windows route both gradients into their shared argmax.
  x.fill(0.0f);
  x[5] = 1.0f;  // the centre pixel (1,1) is the max of every window that holds it
  max_pool2d_forward(y, a, x.data(), d);
  float dy[4] = {1.0f, 2.0f, 3.0f, 4.0f}, dx[16] = {};
  max_pool2d_backward(dx, dy, a, d);
  EXPECT_EQ(dx[5], 1.0f + 2.0f + 3.0f + 4.0f);  // (1,1) lies in all four windows
}

TEST(MaxPool, TiesGoToTheFirstMaxInRowMajorOrder) {
  Tensor x = Tensor::full({1, 1, 5, 5}, 2.0f);
  PoolDims d{.N = 1, .C = 1, .H = 5, .W = 5};
  float y[9];
  int32_t a[9];
  max_pool2d_forward(y, a, x.data(), d);
  // Output (1,1) covers rows 1..3, cols 1..3: the first is (1,1) = 6. Output (0,0) covers
  // rows 0..1, cols 0..1 after clipping: (0,0) = 0.
  EXPECT_EQ(a[0], 0);
  EXPECT_EQ(a[4], 6);
  EXPECT_EQ(a[2], 3);  // output (0,2): cols 3..4 -> (0,3)
}

TEST(MaxPool, NaNIsNotHidden) {
  // 4x4, 3x3 / 2 / 1: output (1,1) covers rows 1..3, cols 1..3; output (1,0) rows 1..3, cols 0..1.
  Tensor x = Tensor::full({1, 1, 4, 4}, 1.0f);
  x[9] = 100.0f;  // (2,1): seen before the NaN in output (1,1)'s scan, and the max of output (1,0)
  x[10] = NAN;    // (2,2)
  PoolDims d{.N = 1, .C = 1, .H = 4, .W = 4};
  float y[4];
  int32_t a[4];
  max_pool2d_forward(y, a, x.data(), d);
  EXPECT_TRUE(std::isnan(y[3])) << "a larger finite value hid the NaN";
  EXPECT_EQ(a[3], 10);
  EXPECT_EQ(y[2], 100.0f);
  EXPECT_EQ(a[2], 9);
  max_pool2d_forward_reference(y, a, x.data(), d);
  EXPECT_TRUE(std::isnan(y[3]));
}

TEST(MaxPool, BitIdenticalAtOneAndTwoThreads) {
  Rng rng(5);
  PoolDims d{.N = 1, .C = 8, .H = 75, .W = 121};
  Tensor x = test::random_tensor({1, 8, 75, 121}, rng), dy = test::random_tensor({1, 8, d.out_h(), d.out_w()}, rng);
  auto run = [&]() {
    Tensor y = Tensor::empty(dy.shape()), dx = Tensor::zeros(x.shape());
    IntTensor a = IntTensor::empty(dy.shape());
    max_pool2d_forward(y.data(), a.data(), x.data(), d);
    max_pool2d_backward(dx.data(), dy.data(), a.data(), d);
    return std::pair{y, dx};
  };
  auto r1 = test::at_threads(1, run), r2 = test::at_threads(2, run);
  EXPECT_TRUE(test::bitwise_equal(r1.first, r2.first));
  EXPECT_TRUE(test::bitwise_equal(r1.second, r2.second));
}

TEST(MaxPool, BadGeometryIsAnErrorWithTheSizes) {
  float y[4], x[4];
  int32_t a[4];
  PoolDims pad{.N = 1, .C = 1, .H = 2, .W = 2, .kh = 2, .kw = 2, .sh = 1, .sw = 1, .ph = 2, .pw = 0};
  try {
    max_pool2d_forward(y, a, x, pad);
    FAIL() << "padding larger than half the kernel was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("padding 2x0"), std::string::npos) << e.what();
  }
  PoolDims small{.N = 1, .C = 1, .H = 1, .W = 1, .kh = 3, .kw = 3, .sh = 2, .sw = 2, .ph = 0, .pw = 0};
  EXPECT_THROW(max_pool2d_forward(y, a, x, small), Error);
}
