#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "kernels/resize.h"
#include "tensor/tensor.h"
#include "tests/kernels/thread_counts.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::kernels;

namespace {
const int64_t kIn[] = {1, 2, 3, 7, 64, 65};
const int64_t kOut[] = {1, 2, 5, 7, 13, 64, 65, 130};

double dot(const Tensor& a, const Tensor& b) {
  double s = 0;
  for (int64_t i = 0; i < a.numel(); ++i) s += static_cast<double>(a[i]) * b[i];
  return s;
}
}  // namespace

TEST(ResizeNearest, FastMatchesReferenceOverSizes) {
  Rng rng(2);
  for (int64_t ih : kIn)
    for (int64_t oh : kOut)
      for (int64_t iw : {int64_t{1}, int64_t{7}, int64_t{65}})
        for (int64_t ow : {int64_t{1}, int64_t{13}, int64_t{130}}) {
          ResizeDims d{.planes = 2, .in_h = ih, .in_w = iw, .out_h = oh, .out_w = ow};
          Tensor x = test::random_tensor({2, ih, iw}, rng), y = Tensor::empty({2, oh, ow}), yr = y.clone();
          resize_nearest_forward(y.data(), x.data(), d);
          resize_nearest_forward_reference(yr.data(), x.data(), d);
          ASSERT_TRUE(test::bitwise_equal(y, yr)) << ih << "x" << iw << " -> " << oh << "x" << ow;
          Tensor dy = test::random_tensor(y.shape(), rng), dx = test::random_tensor(x.shape(), rng), dxr = dx.clone();
          resize_nearest_backward(dx.data(), dy.data(), d);
          resize_nearest_backward_reference(dxr.data(), dy.data(), d);
          ASSERT_TRUE(test::bitwise_equal(dx, dxr)) << ih << "x" << iw << " -> " << oh << "x" << ow;
        }
}

TEST(ResizeNearest, IntegerFactorReplicatesAndBackwardSumsBlocks) {
  Tensor x = Tensor::empty({1, 2, 3});
  for (int i = 0; i < 6; ++i) x[i] = static_cast<float>(i + 1);
  ResizeDims d{.planes = 1, .in_h = 2, .in_w = 3, .out_h = 4, .out_w = 6};
  Tensor y = Tensor::empty({1, 4, 6});
  resize_nearest_forward(y.data(), x.data(), d);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 6; ++j) EXPECT_EQ(y[i * 6 + j], x[(i / 2) * 3 + j / 2]);
  Tensor dy = Tensor::empty({1, 4, 6});
  for (int i = 0; i < 24; ++i) dy[i] = static_cast<float>(i);
  Tensor dx = Tensor::zeros({1, 2, 3});
  resize_nearest_backward(dx.data(), dy.data(), d);
  // input (0,0) collects outputs (0,0), (0,1), (1,0), (1,1) = 0 + 1 + 6 + 7
  EXPECT_EQ(dx[0], 14.0f);
  EXPECT_EQ(dx[5], 16.0f + 17.0f + 22.0f + 23.0f);
}

TEST(ResizeBilinear, FastMatchesReferenceOverSizes) {
  Rng rng(3);
  for (int64_t ih : kIn)
    for (int64_t oh : kOut)
      for (int64_t iw : {int64_t{1}, int64_t{3}, int64_t{64}})
        for (int64_t ow : {int64_t{1}, int64_t{7}, int64_t{65}}) {
          ResizeDims d{.planes = 3, .in_h = ih, .in_w = iw, .out_h = oh, .out_w = ow};
          Tensor x = test::random_tensor({3, ih, iw}, rng), y = Tensor::empty({3, oh, ow}), yr = y.clone();
          resize_bilinear_forward(y.data(), x.data(), d);
          resize_bilinear_forward_reference(yr.data(), x.data(), d);
          // Same expression as the reference (PyTorch's): equal up to where the compiler fuses a
          // multiply-add (-march=native contracts a * b + c * d into an FMA).
          ASSERT_LE(test::max_scaled_error(y, yr, 1e-6, 1e-6), 1.0) << ih << "x" << iw << " -> " << oh << "x" << ow;
          Tensor dy = test::random_tensor(y.shape(), rng), dx = test::random_tensor(x.shape(), rng), dxr = dx.clone();
          resize_bilinear_backward(dx.data(), dy.data(), d);
          resize_bilinear_backward_reference(dxr.data(), dy.data(), d);
          // float sums of up to (out / in)^2 terms against double ones
          ASSERT_LE(test::max_scaled_error(dx, dxr, 3e-5, 1e-5), 1.0) << ih << "x" << iw << " -> " << oh << "x" << ow;
        }
}

// An independent oracle: bilinear interpolation reproduces an affine image exactly, at the
// source point (dst + 0.5) * in / out - 0.5 clamped into [0, in - 1] (computed here in double).
TEST(ResizeBilinear, ReproducesAffineImagesAtPyTorchSourcePoints) {
  for (auto [ih, iw, oh, ow] : {std::array<int64_t, 4>{7, 5, 13, 11}, {64, 65, 33, 40}, {302, 48, 189, 30},
                                std::array<int64_t, 4>{3, 4, 9, 4}}) {
    ResizeDims d{.planes = 1, .in_h = ih, .in_w = iw, .out_h = oh, .out_w = ow};
    Tensor x = Tensor::empty({ih, iw}), y = Tensor::empty({oh, ow});
    for (int64_t h = 0; h < ih; ++h)
      for (int64_t w = 0; w < iw; ++w) x[h * iw + w] = 0.25f * h - 0.5f * w + 3.0f;
    resize_bilinear_forward(y.data(), x.data(), d);
    auto src = [](int64_t i, int64_t in, int64_t out) {
      double s = (i + 0.5) * static_cast<double>(in) / out - 0.5;
      return std::clamp(s, 0.0, static_cast<double>(in - 1));
    };
    for (int64_t i = 0; i < oh; ++i)
      for (int64_t j = 0; j < ow; ++j) {
        const double want = 0.25 * src(i, ih, oh) - 0.5 * src(j, iw, ow) + 3.0;
        ASSERT_NEAR(y[i * ow + j], want, 2e-4 * (1 + std::fabs(want))) << i << "," << j << " of " << oh << "x" << ow;
      }
  }
}

// PyTorch: F.interpolate([[1, 2], [3, 4]], size=(4, 4), mode='bilinear', align_corners=False).
TEST(ResizeBilinear, HandComputedTwoByTwoUpsample) {
  float x[4] = {1, 2, 3, 4}, y[16];
  resize_bilinear_forward(y, x, {.planes = 1, .in_h = 2, .in_w = 2, .out_h = 4, .out_w = 4});
  const float want[16] = {1.0f, 1.25f, 1.75f, 2.0f, 1.5f, 1.75f, 2.25f, 2.5f,
                          2.5f, 2.75f, 3.25f, 3.5f, 3.0f, 3.25f, 3.75f, 4.0f};
  for (int i = 0; i < 16; ++i) EXPECT_FLOAT_EQ(y[i], want[i]) << i;
}

// Halving (the 0.5 view): every output is the mean of its 2x2 block.
TEST(ResizeBilinear, HalvingAveragesTwoByTwoBlocks) {
  Rng rng(4);
  Tensor x = test::random_tensor({3, 6, 8}, rng), y = Tensor::empty({3, 3, 4});
  resize_bilinear_forward(y.data(), x.data(), {.planes = 3, .in_h = 6, .in_w = 8, .out_h = 3, .out_w = 4});
  for (int p = 0; p < 3; ++p)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 4; ++j) {
        auto X = [&](int h, int w) { return x[(p * 6 + h) * 8 + w]; };
        const float m = 0.25f * (X(2 * i, 2 * j) + X(2 * i, 2 * j + 1) + X(2 * i + 1, 2 * j) + X(2 * i + 1, 2 * j + 1));
        EXPECT_NEAR(y[(p * 3 + i) * 4 + j], m, 1e-6);
      }
}

// The backward is the adjoint of the forward: <R(x), g> = <x, R^T(g)>.
TEST(Resize, BackwardIsTheAdjointOfForward) {
  Rng rng(6);
  for (bool bilinear : {false, true})
    for (auto [ih, iw, oh, ow] : {std::array<int64_t, 4>{7, 5, 13, 11}, {64, 65, 33, 40}, {5, 6, 5, 6}}) {
      ResizeDims d{.planes = 2, .in_h = ih, .in_w = iw, .out_h = oh, .out_w = ow};
      Tensor x = test::random_tensor({2, ih, iw}, rng), g = test::random_tensor({2, oh, ow}, rng);
      Tensor y = Tensor::empty(g.shape()), gx = Tensor::zeros(x.shape());
      (bilinear ? resize_bilinear_forward : resize_nearest_forward)(y.data(), x.data(), d);
      (bilinear ? resize_bilinear_backward : resize_nearest_backward)(gx.data(), g.data(), d);
      EXPECT_NEAR(dot(y, g), dot(x, gx), 1e-4 * (1 + std::fabs(dot(y, g)))) << bilinear << " " << ih << "x" << iw;
    }
}

TEST(Resize, BitIdenticalAtOneAndTwoThreads) {
  Rng rng(7);
  ResizeDims d{.planes = 5, .in_h = 38, .in_w = 61, .out_h = 75, .out_w = 121};
  Tensor x = test::random_tensor({5, 38, 61}, rng), g = test::random_tensor({5, 75, 121}, rng);
  for (bool bilinear : {false, true}) {
    auto run = [&]() {
      Tensor y = Tensor::empty(g.shape()), gx = Tensor::zeros(x.shape());
      (bilinear ? resize_bilinear_forward : resize_nearest_forward)(y.data(), x.data(), d);
      (bilinear ? resize_bilinear_backward : resize_nearest_backward)(gx.data(), g.data(), d);
      return std::pair{y, gx};
    };
    auto a = test::at_threads(1, run), b = test::at_threads(2, run);
    EXPECT_TRUE(test::bitwise_equal(a.first, b.first));
    EXPECT_TRUE(test::bitwise_equal(a.second, b.second));
  }
}

TEST(Resize, ViewSizesRoundAndBadFactorsAreErrors) {
  EXPECT_EQ(resized_size(302, 0.5), 151);
  EXPECT_EQ(resized_size(302, 0.625), 189);  // 188.75
  EXPECT_EQ(resized_size(480, 0.625), 300);
  EXPECT_EQ(resized_size(302, 0.875), 264);  // 264.25
  EXPECT_EQ(resized_size(302, 0.75), 227);   // 226.5, half away from zero
  EXPECT_THROW(resized_size(302, 0.0), Error);
  EXPECT_THROW(resized_size(302, NAN), Error);
  float x[1] = {0}, y[1];
  EXPECT_THROW(resize_bilinear_forward(y, x, {.planes = 1, .in_h = 1, .in_w = 1, .out_h = 0, .out_w = 1}), Error);
}
