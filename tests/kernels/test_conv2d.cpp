// conv2d fast kernels against the direct-loop references: forward, input gradient, weight
// and bias gradient, over a sweep of small shapes and over shapes placed at the edges of the
// fast path's blocking (bands of output rows, channel blocks, weight-gradient groups), with
// NaN sentinels around every output; bit-identical results at 1 and 2 threads.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "kernels/conv2d.h"
#include "tensor/error.h"
#include "tensor/threads.h"
#include "tests/kernels/test_conv2d_util.h"

using namespace comac;
using namespace comac::kernels;
using comac::test::Guarded;

namespace {

Conv2dShape make(int64_t N, int64_t Ci, int64_t H, int64_t W, int64_t Co, int64_t k, int64_t stride, int64_t pad) {
  return {.N = N, .Ci = Ci, .H = H, .W = W, .Co = Co, .Kh = k, .Kw = k, .stride_h = stride, .stride_w = stride,
          .pad_h = pad, .pad_w = pad};
}

bool valid(const Conv2dShape& s) { return s.H + 2 * s.pad_h >= s.Kh && s.W + 2 * s.pad_w >= s.Kw; }

// Runs the three fast kernels and the three references on one shape and compares them.
void check_against_reference(const Conv2dShape& s, Rng& rng, bool bias = true) {
  SCOPED_TRACE(s.str());
  const Shape xs{s.N, s.Ci, s.H, s.W}, ws{s.Co, s.Ci, s.Kh, s.Kw}, ys{s.N, s.Co, s.Ho(), s.Wo()};
  Tensor x = test::random_tensor(xs, rng), w = test::random_tensor(ws, rng), b = test::random_tensor({s.Co}, rng);
  Tensor dy = test::random_tensor(ys, rng);
  const double ckk = static_cast<double>(s.Ci * s.Kh * s.Kw);
  const double pix = static_cast<double>(s.N * s.Ho() * s.Wo());

  // forward: overwrites every element of y (interior starts as NaN sentinel)
  Guarded y(ys, nullptr);
  Tensor yr = Tensor::empty(ys);
  conv2d_forward(y.data(), x.data(), w.data(), bias ? b.data() : nullptr, s);
  conv2d_forward_reference(yr.data(), x.data(), w.data(), bias ? b.data() : nullptr, s);
  EXPECT_TRUE(y.guards_intact()) << "forward wrote outside y";
  EXPECT_LE(test::max_scaled_error(y.interior(), yr, 1e-6 * ckk, 1e-5), 1.0) << "forward";

  // input gradient: accumulates onto existing values
  Tensor dx0 = test::random_tensor(xs, rng);
  Guarded dx(xs, &dx0);
  Tensor dxr = dx0.clone();
  conv2d_backward_input(dx.data(), dy.data(), w.data(), s);
  conv2d_backward_input_reference(dxr.data(), dy.data(), w.data(), s);
  EXPECT_TRUE(dx.guards_intact()) << "backward_input wrote outside dx";
  EXPECT_LE(test::max_scaled_error(dx.interior(), dxr, 1e-6 * s.Co * s.Kh * s.Kw + 1e-6, 1e-5), 1.0)
      << "backward_input";

  // weight and bias gradients: accumulate
  Tensor dw0 = test::random_tensor(ws, rng), db0 = test::random_tensor({s.Co}, rng);
  Guarded dw(ws, &dw0), db(Shape{s.Co}, &db0);
  Tensor dwr = dw0.clone(), dbr = db0.clone();
  conv2d_backward_weight(dw.data(), bias ? db.data() : nullptr, dy.data(), x.data(), s);
  conv2d_backward_weight_reference(dwr.data(), bias ? dbr.data() : nullptr, dy.data(), x.data(), s);
  EXPECT_TRUE(dw.guards_intact()) << "backward_weight wrote outside dw";
  EXPECT_TRUE(db.guards_intact()) << "backward_weight wrote outside db";
  EXPECT_LE(test::max_scaled_error(dw.interior(), dwr, 1e-6 * pix + 1e-6, 1e-5), 1.0) << "backward_weight";
  EXPECT_LE(test::max_scaled_error(db.interior(), dbr, 1e-6 * pix + 1e-6, 1e-5), 1.0) << "backward bias";
  if (!bias) {
    EXPECT_TRUE(test::bitwise_equal(db.interior(), db0)) << "db touched with db == nullptr";
  }
}

}  // namespace

// Small shapes: every kernel size the UNet uses and then some, strides 1 and 2, paddings
// 0..3, batch 1 and 2, odd channel counts and spatial sizes down to 1x1.
TEST(Conv2d, FastMatchesReferenceOnSmallShapes) {
  Rng rng(21);
  int checked = 0;
  for (int64_t k : {1, 2, 3, 7})
    for (int64_t stride : {1, 2})
      for (int64_t pad : {0, 1, 2, 3})
        for (auto [H, W] : {std::pair<int64_t, int64_t>{1, 1}, {5, 7}, {8, 3}, {11, 9}})
          for (auto [Ci, Co] : {std::pair<int64_t, int64_t>{1, 1}, {3, 5}, {17, 16}})
            for (int64_t N : {1, 2}) {
              const Conv2dShape s = make(N, Ci, H, W, Co, k, stride, pad);
              if (!valid(s)) continue;
              check_against_reference(s, rng, (k + pad) % 2 == 0);
              ++checked;
            }
  EXPECT_GT(checked, 500);
}

// Non-square kernels, strides and paddings.
TEST(Conv2d, FastMatchesReferenceOnAnisotropicShapes) {
  Rng rng(22);
  const std::vector<Conv2dShape> shapes = {
      {.N = 2, .Ci = 3, .H = 9, .W = 13, .Co = 4, .Kh = 3, .Kw = 1, .stride_h = 1, .stride_w = 2, .pad_h = 1, .pad_w = 0},
      {.N = 1, .Ci = 5, .H = 6, .W = 11, .Co = 7, .Kh = 1, .Kw = 5, .stride_h = 2, .stride_w = 1, .pad_h = 0, .pad_w = 3},
      {.N = 1, .Ci = 2, .H = 10, .W = 4, .Co = 3, .Kh = 7, .Kw = 3, .stride_h = 3, .stride_w = 1, .pad_h = 2, .pad_w = 1},
  };
  for (const Conv2dShape& s : shapes) check_against_reference(s, rng);
}

// Shapes placed on the edges of the blocking: one band just under / at / over the band height,
// several bands with a short last one, the input gradient's taller bands (7x7 kernels), the
// channel blocks (128: 128 vs 129), the weight-gradient groups (8 runs over more than 8
// bands, unevenly), pointwise convs (no im2col) with several bands, and 64 channels.
TEST(Conv2d, FastMatchesReferenceAroundBlockingEdges) {
  Rng rng(23);
  // 64 channels, 3x3, Wo = 16: bands of 8 rows (128 pixels).
  const Conv2dTiling base = conv2d_tiling(make(1, 64, 8, 16, 64, 3, 1, 1));
  ASSERT_EQ(base.rows, 8);
  for (int64_t H : {7, 8, 9, 17}) {
    const Conv2dShape s = make(1, 64, H, 16, 64, 3, 1, 1);
    EXPECT_EQ(conv2d_tiling(s).bands, (H + 7) / 8);
    check_against_reference(s, rng);
  }
  // Channel blocks of at most 128: 129 output channels are two forward/weight items, 129 input
  // channels two input-gradient items.
  {
    const Conv2dShape s = make(1, 129, 5, 6, 129, 3, 2, 1);
    const Conv2dTiling t = conv2d_tiling(s);
    EXPECT_EQ(t.co_block, 65);
    EXPECT_EQ(t.ci_block, 65);
    check_against_reference(s, rng);
    check_against_reference(make(1, 128, 4, 5, 128, 3, 1, 1), rng, false);
  }
  // Weight-gradient groups: 2 images x 5 bands = 10 bands in 8 runs of 1 or 2.
  {
    const Conv2dShape s = make(2, 64, 40, 16, 17, 3, 1, 1);
    const Conv2dTiling t = conv2d_tiling(s);
    EXPECT_EQ(t.bands, 5);
    EXPECT_EQ(t.groups, 8);
    check_against_reference(s, rng);
  }
  // 7x7 stride 1: input-gradient bands of at least 6 rows, so that bands two apart are disjoint.
  {
    const Conv2dShape s = make(1, 16, 40, 40, 8, 7, 1, 3);
    const Conv2dTiling t = conv2d_tiling(s, true);
    EXPECT_GE(t.rows, 6);
    EXPECT_GE(t.bands, 3);
    EXPECT_GT(conv2d_tiling(s).bands, t.bands);
    check_against_reference(s, rng);
  }
  // 7x7 stride 2 (the ImageNet stem) and 3x3 stride 2 with several bands.
  check_against_reference(make(1, 3, 37, 80, 16, 7, 2, 3), rng);
  check_against_reference(make(2, 32, 33, 30, 24, 3, 2, 1), rng);
  // Pointwise: 1x1 stride 1 reads x in place; several bands.
  {
    const Conv2dShape s = make(2, 64, 70, 32, 33, 1, 1, 0);
    EXPECT_GE(conv2d_tiling(s).bands, 2);
    check_against_reference(s, rng);
  }
  // 1x1 stride 2 downsample and 1x1 with padding (the im2col path).
  check_against_reference(make(1, 64, 31, 17, 128, 1, 2, 0), rng, false);
  check_against_reference(make(1, 3, 6, 5, 4, 1, 1, 2), rng);
}

// Same inputs at 1 and 2 threads: every output bit-identical (the tiling depends on the shape
// only, and all partial sums are added in a fixed order).
TEST(Conv2d, BitIdenticalAtOneAndTwoThreads) {
  Rng rng(24);
  for (const Conv2dShape& s : {make(2, 64, 17, 16, 129, 3, 1, 1), make(1, 16, 40, 40, 8, 7, 1, 3),
                               make(2, 64, 70, 32, 33, 1, 1, 0), make(2, 32, 33, 30, 24, 3, 2, 1)}) {
    SCOPED_TRACE(s.str());
    const Shape xs{s.N, s.Ci, s.H, s.W}, ws{s.Co, s.Ci, s.Kh, s.Kw}, ys{s.N, s.Co, s.Ho(), s.Wo()};
    Tensor x = test::random_tensor(xs, rng), w = test::random_tensor(ws, rng), b = test::random_tensor({s.Co}, rng);
    Tensor dy = test::random_tensor(ys, rng);
    Tensor out[2][4];
    for (int t = 1; t <= 2; ++t) {
      set_num_threads(t);
      Tensor y = Tensor::empty(ys), dx = Tensor::zeros(xs), dw = Tensor::zeros(ws), db = Tensor::zeros({s.Co});
      conv2d_forward(y.data(), x.data(), w.data(), b.data(), s);
      conv2d_backward_input(dx.data(), dy.data(), w.data(), s);
      conv2d_backward_weight(dw.data(), db.data(), dy.data(), x.data(), s);
      out[t - 1][0] = y;
      out[t - 1][1] = dx;
      out[t - 1][2] = dw;
      out[t - 1][3] = db;
    }
    set_num_threads(2);
    for (int i = 0; i < 4; ++i) EXPECT_TRUE(test::bitwise_equal(out[0][i], out[1][i])) << "output " << i;
  }
}

TEST(Conv2d, BadShapesAreErrorsNamingTheShape) {
  float dummy[16] = {};
  auto message = [&](const Conv2dShape& s) {
    try {
      conv2d_forward(dummy, dummy, dummy, nullptr, s);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(make(1, 3, 2, 2, 4, 5, 1, 0)).find("kernel larger than the padded input: x[1,3,2,2] w[4,3,5,5]"),
            std::string::npos);
  EXPECT_NE(message(make(1, 0, 4, 4, 4, 3, 1, 1)).find("sizes must be positive"), std::string::npos);
  EXPECT_NE(message(make(1, 1, 4, 4, 1, 3, 0, 1)).find("stride must be positive"), std::string::npos);
  EXPECT_NE(message(make(1, 1, 4, 4, 1, 3, 1, -1)).find("padding must be non-negative"), std::string::npos);
}

// The property the race-free input gradient rests on: in conv2d_tiling(s, true), bands two
// apart read disjoint input rows (so all even bands, then all odd ones, can scatter at once).
TEST(Conv2d, InputGradientBandsTwoApartAreDisjoint) {
  int checked = 0;
  for (int64_t k = 1; k <= 7; ++k)
    for (int64_t stride = 1; stride <= 3; ++stride)
      for (int64_t pad = 0; pad <= 3; ++pad)
        for (int64_t H : {1, 7, 30, 151, 302})
          for (int64_t W : {1, 16, 240})
            for (int64_t Ci : {3, 64, 512}) {
              const Conv2dShape s = make(1, Ci, H, W, 64, k, stride, pad);
              if (!valid(s)) continue;
              const Conv2dTiling t = conv2d_tiling(s, true);
              ASSERT_EQ(t.bands, (s.Ho() + t.rows - 1) / t.rows) << s.str();
              for (int64_t b = 0; b + 2 < t.bands; ++b) {
                const int64_t last_out = std::min(s.Ho(), (b + 1) * t.rows) - 1;
                const int64_t last_in = last_out * stride - pad + k - 1;
                const int64_t first_in_b2 = (b + 2) * t.rows * stride - pad;
                ASSERT_LT(last_in, first_in_b2) << s.str() << " band " << b << " rows " << t.rows;
              }
              ++checked;
            }
  EXPECT_GT(checked, 1000);
}
