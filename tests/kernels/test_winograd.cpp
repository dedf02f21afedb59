// Winograd F(4x4, 3x3) and F(2x2, 3x3) against the direct double-accumulation reference,
// forward, input gradient and weight gradient, over sizes around the tile edges (H, W = 1 .. m+2 and around
// multiples of m), tile blocks that cross tile rows and images, output-channel splits; bit
// identity at 1 and 2 threads; conv2d's dispatch; the error messages.
//
// Tolerance: Winograd's rounding error is absolute in the transformed domain, so it is stated
// against the output's scale: max |fast - ref| <= tol * max |ref|, with tol = 4e-5 for
// F(4x4) and 4e-6 for F(2x2) (inputs and weights uniform in [-1, 1)). Measured at the
// UNetResNet34 layer shapes (bench_winograd, counter rel_err, against im2col): F(4x4) 6.6e-6
// (64 -> 64 at 152x240) to 1.9e-5 (512 -> 256 at 38x60); F(2x2) 3.5e-7 to 1.2e-6.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "kernels/conv2d.h"
#include "kernels/conv_common.h"
#include "kernels/winograd.h"
#include "tests/kernels/test_conv2d_util.h"
#include "tests/kernels/thread_counts.h"
#include "tests/support/error_text.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::kernels;

namespace {
Conv2dShape shape3x3(int64_t N, int64_t ci, int64_t co, int64_t h, int64_t w) {
  return {.N = N, .Ci = ci, .H = h, .W = w, .Co = co, .Kh = 3, .Kw = 3, .pad_h = 1, .pad_w = 1};
}
double tolerance(int m) { return m == 4 ? 4e-5 : 4e-6; }
// max |a - b| / max |b|.
double rel_to_max(const Tensor& a, const Tensor& b) {
  double e = 0, mx = 0;
  for (int64_t i = 0; i < a.numel(); ++i) {
    e = std::max(e, std::fabs(static_cast<double>(a[i]) - b[i]));
    mx = std::max(mx, std::fabs(static_cast<double>(b[i])));
  }
  return e / std::max(mx, 1e-30);
}

// Runs forward (with bias, into a sentinel-guarded output) and input gradient (accumulating
// onto a non-zero dx) for one shape and tile size against the references.
void check_shape(const Conv2dShape& s, int m, Rng& rng) {
  const Tensor x = test::random_tensor({s.N, s.Ci, s.H, s.W}, rng), w = test::random_tensor({s.Co, s.Ci, 3, 3}, rng);
  const Tensor b = test::random_tensor({s.Co}, rng), dy = test::random_tensor({s.N, s.Co, s.H, s.W}, rng);
  const Tensor dx0 = test::random_tensor(x.shape(), rng);
  test::Guarded y({s.N, s.Co, s.H, s.W}, nullptr);
  winograd_conv3x3_forward(y.data(), x.data(), w.data(), b.data(), s, m);
  Tensor r = Tensor::empty({s.N, s.Co, s.H, s.W});
  conv2d_forward_reference(r.data(), x.data(), w.data(), b.data(), s);
  EXPECT_TRUE(y.guards_intact()) << s.str() << " m=" << m;
  EXPECT_LE(rel_to_max(y.interior(), r), tolerance(m)) << "forward " << s.str() << " m=" << m;

  test::Guarded dx(x.shape(), &dx0);
  winograd_conv3x3_backward_input(dx.data(), dy.data(), w.data(), s, m);
  Tensor dr = dx0.clone();
  conv2d_backward_input_reference(dr.data(), dy.data(), w.data(), s);
  EXPECT_TRUE(dx.guards_intact()) << s.str() << " m=" << m;
  EXPECT_LE(rel_to_max(dx.interior(), dr), tolerance(m)) << "input grad " << s.str() << " m=" << m;

  const Tensor dw0 = test::random_tensor(w.shape(), rng), db0 = test::random_tensor({s.Co}, rng);
  test::Guarded dw(w.shape(), &dw0);
  Tensor db = db0.clone(), dwr = dw0.clone(), dbr = db0.clone();
  winograd_conv3x3_backward_weight(dw.data(), db.data(), dy.data(), x.data(), s, m);
  conv2d_backward_weight_reference(dwr.data(), dbr.data(), dy.data(), x.data(), s);
  EXPECT_TRUE(dw.guards_intact()) << s.str() << " m=" << m;
  // The accumulated-onto values are O(1); the gradient itself is O(sqrt(N H W)).
  Tensor dwr_only = dwr.clone(), dw_only = dw.interior();
  for (int64_t i = 0; i < dw_only.numel(); ++i) dw_only[i] -= dw0[i], dwr_only[i] -= dw0[i];
  EXPECT_LE(rel_to_max(dw_only, dwr_only), tolerance(m)) << "weight grad " << s.str() << " m=" << m;
  EXPECT_LE(test::max_scaled_error(db, dbr, 1e-5 * s.N * s.H * s.W, 1e-5), 1.0) << "bias grad " << s.str();
}
}  // namespace

TEST(Winograd, MatchesReferenceAroundTileEdges) {
  Rng rng(1);
  for (int m : {2, 4})
    for (int64_t h : {1, 2, 3, 4, 5, 6, 7, 9, 12})
      for (int64_t w : {1, 3, 4, 5, 8, 11})
        check_shape(shape3x3(h == 5 ? 2 : 1, h == 3 ? 1 : 5, w == 4 ? 1 : 3, h, w), m, rng);
}

TEST(Winograd, MatchesReferenceAcrossBlocksRowsImagesAndChannelSplits) {
  Rng rng(2);
  // Shapes chosen (and checked) so that tile blocks start mid-row and mid-image, and the
  // output channels are split between work items.
  const Conv2dShape cases[] = {shape3x3(2, 24, 40, 23, 37), shape3x3(3, 100, 20, 18, 50), shape3x3(1, 64, 48, 19, 30),
                               shape3x3(2, 16, 24, 60, 70)};
  bool saw_mid_row = false, saw_co_split = false, saw_multi_block = false, saw_groups = false;
  for (const Conv2dShape& s : cases)
    for (int m : {2, 4}) {
      const WinogradTiling t = winograd_tiling(s, m), tw = winograd_weight_grad_tiling(s, m);
      const int64_t tiles = s.N * t.tiles_h * t.tiles_w;
      saw_multi_block |= t.tile_block < tiles;
      saw_mid_row |= t.tile_block < tiles && t.tile_block % t.tiles_w != 0;
      saw_co_split |= t.co_block < s.Co;
      saw_groups |= tw.groups > 1 && tw.tile_block < tiles && tw.groups < ceil_div(tiles, tw.tile_block);
      check_shape(s, m, rng);
    }
  EXPECT_TRUE(saw_multi_block && saw_mid_row && saw_co_split && saw_groups)
      << "the cases no longer reach the blocking edges";
}

TEST(Winograd, BitIdenticalAtOneAndTwoThreads) {
  Rng rng(3);
  const Conv2dShape s = shape3x3(2, 32, 40, 33, 47);
  const Tensor x = test::random_tensor({s.N, s.Ci, s.H, s.W}, rng), w = test::random_tensor({s.Co, s.Ci, 3, 3}, rng);
  const Tensor b = test::random_tensor({s.Co}, rng), dy = test::random_tensor({s.N, s.Co, s.H, s.W}, rng);
  for (int m : {2, 4}) {
    auto run = [&] {
      Tensor y = Tensor::empty(dy.shape()), dx = Tensor::zeros(x.shape()), dw = Tensor::zeros(w.shape());
      winograd_conv3x3_forward(y.data(), x.data(), w.data(), b.data(), s, m);
      winograd_conv3x3_backward_input(dx.data(), dy.data(), w.data(), s, m);
      winograd_conv3x3_backward_weight(dw.data(), nullptr, dy.data(), x.data(), s, m);
      return std::vector<Tensor>{y, dx, dw};
    };
    auto one = test::at_threads(1, run), two = test::at_threads(2, run);
    for (int i = 0; i < 3; ++i) EXPECT_TRUE(test::bitwise_equal(one[i], two[i])) << "m=" << m << " output " << i;
  }
}

TEST(Winograd, Conv2dDispatchesLargeThreeByThreeConvs) {
  Rng rng(4);
  // 40x40 with 16 channels: conv2d_forward / conv2d_backward_input take the Winograd path.
  const Conv2dShape s = shape3x3(1, 16, 16, 40, 40);
  const Tensor x = test::random_tensor({1, 16, 40, 40}, rng), w = test::random_tensor({16, 16, 3, 3}, rng);
  const Tensor b = test::random_tensor({16}, rng), dy = test::random_tensor({1, 16, 40, 40}, rng);
  Tensor y = Tensor::empty({1, 16, 40, 40}), yw = y.clone(), r = y.clone();
  conv2d_forward(y.data(), x.data(), w.data(), b.data(), s);
  winograd_conv3x3_forward(yw.data(), x.data(), w.data(), b.data(), s, 4);
  conv2d_forward_reference(r.data(), x.data(), w.data(), b.data(), s);
  EXPECT_TRUE(test::bitwise_equal(y, yw));
  EXPECT_LE(rel_to_max(y, r), tolerance(4));
  Tensor dx = Tensor::zeros(x.shape()), dxw = dx.clone();
  conv2d_backward_input(dx.data(), dy.data(), w.data(), s);
  winograd_conv3x3_backward_input(dxw.data(), dy.data(), w.data(), s, 4);
  EXPECT_TRUE(test::bitwise_equal(dx, dxw));
}

TEST(Winograd, RejectsOtherConvsNamingTheShape) {
  Tensor buf = Tensor::zeros({4096});
  Conv2dShape s = shape3x3(1, 2, 2, 8, 8);
  s.stride_h = 2;
  EXPECT_FALSE(winograd_applicable(s));
  const std::string e = test::error_text([&] { winograd_conv3x3_forward(buf.data(), buf.data(), buf.data(), nullptr, s); });
  EXPECT_NE(e.find("3x3 kernel, stride 1, padding 1"), std::string::npos) << e;
  EXPECT_NE(e.find("x[1,2,8,8]"), std::string::npos) << e;
  s = shape3x3(1, 2, 2, 8, 8);
  const std::string e2 =
      test::error_text([&] { winograd_conv3x3_backward_input(buf.data(), buf.data(), buf.data(), s, 3); });
  EXPECT_NE(e2.find("tile size 3"), std::string::npos) << e2;
}
