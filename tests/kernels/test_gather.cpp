#include <gtest/gtest.h>

#include "kernels/gather.h"
#include "tensor/tensor.h"
#include "tests/kernels/thread_counts.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::kernels;

namespace {
// Pixels drawn so that many points share one (the scatter-add must sum them).
IntTensor random_pixels(int64_t M, int64_t H, int64_t W, Rng& rng) {
  IntTensor p = IntTensor::empty({M, 2});
  for (int64_t m = 0; m < M; ++m) {
    p[2 * m] = static_cast<int32_t>(rng.below(H));
    p[2 * m + 1] = static_cast<int32_t>(rng.below(W));
  }
  return p;
}
}  // namespace

TEST(GatherPixels, FastMatchesReferenceOverSizes) {
  Rng rng(1);
  for (int64_t C : {1, 3, 16, 17, 64})
    for (auto [H, W] : {std::pair<int64_t, int64_t>{1, 1}, {7, 5}, {31, 65}})
      for (int64_t M : {0, 1, 255, 256, 257, 3000}) {
        Tensor x = test::random_tensor({C, H, W}, rng);
        IntTensor pix = random_pixels(M, H, W, rng);
        Tensor y = Tensor::empty({M, C}), yr = y.clone();
        gather_pixels_forward(y.data(), x.data(), pix.data(), M, C, H, W);
        gather_pixels_forward_reference(yr.data(), x.data(), pix.data(), M, C, H, W);
        ASSERT_TRUE(test::bitwise_equal(y, yr)) << C << " " << H << "x" << W << " M " << M;
        Tensor dy = test::random_tensor({M, C}, rng), dx = test::random_tensor(x.shape(), rng), dxr = dx.clone();
        gather_pixels_backward(dx.data(), dy.data(), pix.data(), M, C, H, W);
        gather_pixels_backward_reference(dxr.data(), dy.data(), pix.data(), M, C, H, W);
        // Both add the points in order per pixel: the same sums bit for bit.
        ASSERT_TRUE(test::bitwise_equal(dx, dxr)) << C << " " << H << "x" << W << " M " << M;
      }
}

TEST(GatherPixels, HandComputedAndSharedPixelsAdd) {
  // x [2, 2, 3]: channel c, pixel (r, q) holds 100 c + 10 r + q.
  float x[12];
  for (int c = 0; c < 2; ++c)
    for (int r = 0; r < 2; ++r)
      for (int q = 0; q < 3; ++q) x[(c * 2 + r) * 3 + q] = 100.0f * c + 10.0f * r + q;
  int32_t pix[6] = {1, 2, 0, 0, 1, 2};
  float y[6];
  gather_pixels_forward(y, x, pix, 3, 2, 2, 3);
  EXPECT_EQ(y[0], 12.0f);
  EXPECT_EQ(y[1], 112.0f);
  EXPECT_EQ(y[2], 0.0f);
  EXPECT_EQ(y[5], 112.0f);
  float dy[6] = {1, 2, 3, 4, 5, 6}, dx[12] = {};
  gather_pixels_backward(dx, dy, pix, 3, 2, 2, 3);
  EXPECT_EQ(dx[5], 1.0f + 5.0f);       // channel 0, pixel (1, 2): points 0 and 2
  EXPECT_EQ(dx[6 + 5], 2.0f + 6.0f);   // channel 1
  EXPECT_EQ(dx[6], 4.0f);              // channel 1, pixel (0, 0): point 1
}

TEST(GatherPixels, OutsideTheImageIsAnErrorNamingPointAndSize) {
  float x[6] = {}, y[2];
  int32_t pix[4] = {0, 0, 2, 1};  // point 1 at row 2 of a 2-row image
  try {
    gather_pixels_forward(y, x, pix, 2, 1, 2, 3);
    FAIL() << "a pixel outside the image was accepted";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("point 1"), std::string::npos) << m;
    EXPECT_NE(m.find("row 2"), std::string::npos) << m;
    EXPECT_NE(m.find("2 rows x 3 cols"), std::string::npos) << m;
  }
  int32_t neg[2] = {0, -1};
  EXPECT_THROW(gather_pixels_backward(x, y, neg, 1, 1, 2, 3), Error);
}

TEST(GatherPixels, BitIdenticalAtOneAndTwoThreads) {
  Rng rng(3);
  const int64_t C = 64, H = 40, W = 60, M = 5000;
  Tensor x = test::random_tensor({C, H, W}, rng), dy = test::random_tensor({M, C}, rng);
  IntTensor pix = random_pixels(M, H, W, rng);
  auto run = [&]() {
    Tensor y = Tensor::empty({M, C}), dx = Tensor::zeros(x.shape());
    gather_pixels_forward(y.data(), x.data(), pix.data(), M, C, H, W);
    gather_pixels_backward(dx.data(), dy.data(), pix.data(), M, C, H, W);
    return std::pair{y, dx};
  };
  auto a = test::at_threads(1, run), b = test::at_threads(2, run);
  EXPECT_TRUE(test::bitwise_equal(a.first, b.first));
  EXPECT_TRUE(test::bitwise_equal(a.second, b.second));
}

// Sizes around the 64 x 64 tiles.
TEST(NchwToRows, FastMatchesReferenceAroundTiles) {
  Rng rng(2);
  for (int64_t N : {1, 2})
    for (int64_t C : {1, 11, 63, 64, 65})
      for (int64_t HW : {1, 7, 63, 64, 65, 1000}) {
        Tensor x = test::random_tensor({N, C, HW}, rng), y = Tensor::full({N * HW, C}, NAN), yr = y.clone();
        nchw_to_rows_forward(y.data(), x.data(), N, C, HW);
        nchw_to_rows_forward_reference(yr.data(), x.data(), N, C, HW);
        ASSERT_TRUE(test::bitwise_equal(y, yr)) << N << " " << C << " " << HW;
        Tensor dy = test::random_tensor(y.shape(), rng), dx = test::random_tensor(x.shape(), rng), dxr = dx.clone();
        nchw_to_rows_backward(dx.data(), dy.data(), N, C, HW);
        nchw_to_rows_backward_reference(dxr.data(), dy.data(), N, C, HW);
        ASSERT_TRUE(test::bitwise_equal(dx, dxr)) << N << " " << C << " " << HW;
      }
}
