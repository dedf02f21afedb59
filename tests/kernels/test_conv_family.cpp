// The conv2d family (kernels/conv2d.h) through the shared tester (conv_tester.h): every
// algorithm against the whole-map reference of the test's own stacked input, over small
// shapes (kernel sizes 1 to 7, strides, paddings, odd sizes down to 1x1, channel counts off
// any vector width), shapes at the edges of the im2col blocking and of the Winograd tiles and
// work items, and pixel lists (borders, repeats, several point blocks and channel chunks);
// each with one or two input parts and the pre-op on or off. Then what the sweep does not
// cover: Auto's thresholds, the race-free input-gradient bands, and the error messages.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <tuple>
#include <vector>

#include "kernels/conv2d_at.h"
#include "kernels/conv2d_direct.h"
#include "kernels/conv2d_im2col.h"
#include "kernels/conv_common.h"
#include "kernels/winograd.h"
#include "tests/kernels/conv_tester.h"
#include "tests/support/error_text.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::kernels;
using comac::test::check_conv;
using comac::test::ConvCase;
using comac::test::conv_case_kind;

namespace {
Conv2dShape make(int64_t N, int64_t Ci, int64_t H, int64_t W, int64_t Co, int64_t k, int64_t stride, int64_t pad) {
  return {.N = N, .Ci = Ci, .H = H, .W = W, .Co = Co, .Kh = k, .Kw = k, .stride_h = stride, .stride_w = stride,
          .pad_h = pad, .pad_w = pad};
}
Conv2dShape shape3x3(int64_t N, int64_t ci, int64_t co, int64_t h, int64_t w) { return make(N, ci, h, w, co, 3, 1, 1); }
bool valid(const Conv2dShape& s) { return s.H + 2 * s.pad_h >= s.Kh && s.W + 2 * s.pad_w >= s.Kw; }
}  // namespace

// Every kernel size the UNet uses and then some, strides 1 and 2, paddings 0..3, batch 1 and
// 2, odd channel counts and spatial sizes down to 1x1; the input kinds cycle over the shapes,
// and the stride-1 single images also run at a pixel list.
TEST(ConvFamily, SmallShapes) {
  Rng rng(21);
  int cases = 0, runs = 0, winograd = 0, pixels = 0;
  for (int64_t k : {1, 2, 3, 5, 7})
    for (int64_t stride : {1, 2})
      for (int64_t pad : {0, 1, 2, 3})
        for (auto [H, W] : {std::pair<int64_t, int64_t>{1, 1}, {5, 7}, {8, 3}, {11, 9}})
          for (auto [Ci, Co] : {std::pair<int64_t, int64_t>{1, 1}, {3, 5}, {17, 16}})
            for (int64_t N : {1, 2}) {
              const Conv2dShape s = make(N, Ci, H, W, Co, k, stride, pad);
              if (!valid(s)) continue;
              ConvCase c = conv_case_kind(s, cases, (k + pad) % 2 == 0);
              runs += check_conv(c, rng);
              winograd += conv2d_algo_applies(ConvAlgo::Winograd4, s, {});
              if (N == 1 && stride == 1 && s.Ho() >= H && s.Wo() >= W && cases % 2 == 0) {
                c.pixels = 11;
                runs += check_conv(c, rng);
                ++pixels;
              }
              ++cases;
            }
  EXPECT_GT(cases, 600);
  EXPECT_GT(winograd, 20);
  EXPECT_GT(pixels, 60);
  EXPECT_GT(runs, 3 * cases);
}

// Non-square kernels, strides and paddings.
TEST(ConvFamily, AnisotropicShapes) {
  Rng rng(22);
  const std::vector<Conv2dShape> shapes = {
      {.N = 2, .Ci = 3, .H = 9, .W = 13, .Co = 4, .Kh = 3, .Kw = 1, .stride_h = 1, .stride_w = 2, .pad_h = 1, .pad_w = 0},
      {.N = 1, .Ci = 5, .H = 6, .W = 11, .Co = 7, .Kh = 1, .Kw = 5, .stride_h = 2, .stride_w = 1, .pad_h = 0, .pad_w = 3},
      {.N = 1, .Ci = 2, .H = 10, .W = 4, .Co = 3, .Kh = 7, .Kw = 3, .stride_h = 3, .stride_w = 1, .pad_h = 2, .pad_w = 1},
      {.N = 1, .Ci = 6, .H = 7, .W = 9, .Co = 5, .Kh = 1, .Kw = 3, .pad_h = 0, .pad_w = 1},
  };
  for (int kind = 0; kind < 4; ++kind)
    for (const Conv2dShape& s : shapes) check_conv(conv_case_kind(s, kind), rng);
  check_conv({.s = shapes[3], .head = 2, .preop = true, .pixels = 20}, rng);
}

// Shapes on the edges of the im2col blocking (conv2d_tiling): one band just under / at / over
// the band height, several bands with a short last one, the input gradient's taller bands
// (7x7 kernels), the channel blocks (128 vs 129), the weight-gradient groups (8 runs over
// more than 8 bands, unevenly), pointwise convs (no im2col) with several bands; each at 1 and
// 2 threads.
TEST(ConvFamily, Im2colBlockingEdges) {
  Rng rng(23);
  int kind = 0;
  auto check = [&](const Conv2dShape& s, bool bias = true) { check_conv(conv_case_kind(s, kind++, bias), rng, true); };
  ASSERT_EQ(conv2d_tiling(make(1, 64, 8, 16, 64, 3, 1, 1)).rows, 8);  // 64 channels, 3x3, Wo = 16: 128-pixel bands
  for (int64_t H : {7, 8, 9, 17}) {
    const Conv2dShape s = make(1, 64, H, 16, 64, 3, 1, 1);
    EXPECT_EQ(conv2d_tiling(s).bands, (H + 7) / 8);
    check(s);
  }
  {
    const Conv2dShape s = make(1, 129, 5, 6, 129, 3, 2, 1);
    EXPECT_EQ(conv2d_tiling(s).co_block, 65);
    EXPECT_EQ(conv2d_tiling(s).ci_block, 65);
    check(s);
    check(make(1, 128, 4, 5, 128, 3, 1, 1), false);
  }
  {
    const Conv2dShape s = make(2, 64, 40, 16, 17, 3, 1, 1);  // 2 images x 5 bands in 8 runs of 1 or 2
    EXPECT_EQ(conv2d_tiling(s).bands, 5);
    EXPECT_EQ(conv2d_tiling(s).groups, 8);
    check(s);
  }
  {
    const Conv2dShape s = make(1, 16, 40, 40, 8, 7, 1, 3);  // input-gradient bands of at least 6 rows
    const Conv2dTiling t = conv2d_tiling(s, true);
    EXPECT_GE(t.rows, 6);
    EXPECT_GE(t.bands, 3);
    EXPECT_GT(conv2d_tiling(s).bands, t.bands);
    check(s);
  }
  check(make(1, 3, 37, 80, 16, 7, 2, 3));  // the ImageNet stem
  check(make(2, 32, 33, 30, 24, 3, 2, 1));
  {
    const Conv2dShape s = make(2, 64, 70, 32, 33, 1, 1, 0);  // pointwise: x read in place, several bands
    EXPECT_GE(conv2d_tiling(s).bands, 2);
    check(s);
  }
  check(make(1, 64, 31, 17, 128, 1, 2, 0), false);  // 1x1 stride 2 downsample
  check(make(1, 3, 6, 5, 4, 1, 1, 2));             // 1x1 with padding (the im2col path)
}

// Sizes around the Winograd tiles (H, W = 1 .. m + 2 and around multiples of m, m = 2 and 4),
// batch 1 and 2, channel counts below Auto's threshold (so Auto is im2col there).
TEST(ConvFamily, WinogradTileEdges) {
  Rng rng(1);
  int kind = 0;
  for (int64_t h : {1, 2, 3, 4, 5, 6, 7, 9, 12})
    for (int64_t w : {1, 3, 4, 5, 8, 11}) {
      const Conv2dShape s = shape3x3(h == 5 ? 2 : 1, h == 3 ? 1 : 5, w == 4 ? 1 : 3, h, w);
      EXPECT_EQ(check_conv(conv_case_kind(s, kind++), rng), 5 + conv2d_direct_applicable(s));  // + direct at 1 channel
    }
}

// The direct kernel (few input channels, stride 1) around its register tiles: the stem's 3 -> 16
// at 7x7 on maps whose width leaves a short last tile (every build's tile width, 8, 16 or 24,
// divides none of 50 and 13), output channels that fill whole channel blocks (16) and leave a
// partial one (17, 5), batch 2, paddings that shrink and grow the map; at 1 and 2 threads.
TEST(ConvFamily, DirectTileEdges) {
  Rng rng(29);
  int kind = 0;
  for (const Conv2dShape& s : {make(1, 3, 21, 50, 16, 7, 1, 3), make(2, 3, 9, 13, 17, 7, 1, 3),
                               make(1, 4, 12, 50, 5, 5, 1, 0), make(1, 1, 6, 13, 16, 3, 1, 2),
                               make(1, 2, 10, 26, 16, 3, 1, 1)}) {
    ASSERT_TRUE(conv2d_direct_applicable(s)) << s.str();
    EXPECT_EQ(conv2d_auto_algo(s, {}), ConvAlgo::Direct) << s.str();
    const int winograd = conv2d_algo_applies(ConvAlgo::Winograd4, s, {}) ? 2 : 0;
    EXPECT_EQ(check_conv(conv_case_kind(s, kind++), rng, true), 4 + winograd);  // auto, im2col, direct, reference
  }
  EXPECT_EQ(conv2d_auto_algo(make(1, 3, 9, 9, 16, 1, 1, 0), {}), ConvAlgo::Im2col);  // 1x1 stays im2col
  EXPECT_EQ(conv2d_auto_algo(make(1, 5, 9, 9, 16, 7, 1, 3), {}), ConvAlgo::Im2col);  // 5 channels
  EXPECT_EQ(conv2d_auto_algo(make(1, 3, 9, 9, 16, 7, 2, 3), {}), ConvAlgo::Im2col);  // stride 2
}

// Tile blocks that start mid-row and mid-image, output channels split between work items,
// weight-gradient groups; Auto takes Winograd4 on these; at 1 and 2 threads.
TEST(ConvFamily, WinogradBlockingEdges) {
  Rng rng(2);
  const Conv2dShape cases[] = {shape3x3(2, 24, 40, 23, 37), shape3x3(3, 100, 20, 18, 50), shape3x3(1, 64, 48, 19, 30),
                               shape3x3(2, 16, 24, 60, 70), shape3x3(1, 40, 20, 40, 37)};
  bool saw_mid_row = false, saw_co_split = false, saw_multi_block = false, saw_groups = false;
  int kind = 0, auto_winograd = 0;
  for (const Conv2dShape& s : cases) {
    for (int m : {2, 4}) {
      const WinogradTiling t = winograd_tiling(s, m), tw = winograd_weight_grad_tiling(s, m);
      const int64_t tiles = s.N * t.tiles_h * t.tiles_w;
      saw_multi_block |= t.tile_block < tiles;
      saw_mid_row |= t.tile_block < tiles && t.tile_block % t.tiles_w != 0;
      saw_co_split |= t.co_block < s.Co;
      saw_groups |= tw.groups > 1 && tw.tile_block < tiles && tw.groups < ceil_div(tiles, tw.tile_block);
    }
    auto_winograd += conv2d_auto_algo(s, {}) == ConvAlgo::Winograd4;
    check_conv(conv_case_kind(s, kind++), rng, true);
  }
  EXPECT_TRUE(saw_multi_block && saw_mid_row && saw_co_split && saw_groups)
      << "the cases no longer reach the blocking edges";
  EXPECT_EQ(auto_winograd, conv2d_winograd_min_pixels() <= 570 ? 5 : 4);  // 1x19x30 is the small one
}

// Pixel lists: more than one 64-point block, channel chunks of 16 with one straddling the
// split, no head, the pre-op on and off (also from mid-group), 1x1 and 3x3, an empty list; at 1
// and 2 threads.
TEST(ConvFamily, PixelListEdges) {
  Rng rng(11);
  const std::vector<ConvCase> cases = {
      {.s = shape3x3(1, 40, 20, 13, 17), .head = 16, .preop = true, .pixels = 300},
      {.s = shape3x3(1, 40, 9, 8, 9), .head = 0, .preop = true, .pixels = 40},
      {.s = shape3x3(1, 8, 7, 9, 11), .head = 5, .preop = false, .pixels = 600},
      {.s = make(1, 10, 8, 7, 5, 1, 1, 0), .head = 4, .preop = false, .pixels = 30},
      {.s = shape3x3(1, 56, 24, 30, 41), .head = 16, .preop = true, .pixels = 1500},
      {.s = shape3x3(1, 6, 4, 5, 5), .head = 2, .preop = true, .pixels = 0},
      // the pre-op starting inside a gather group of 8 channels (head 5), on a small map where
      // many points' windows cross the border and take the tap-by-tap path
      {.s = shape3x3(1, 20, 12, 11, 13), .head = 5, .preop = true, .pixels = 200},
      // maps of several 16-row bands (the kernels' unit of work): windows across band edges,
      // many points sharing a pixel; a 5 x 5 window (4 halo rows); pads wider than the window
      // reaches (pad 3 on 3 x 3: the last column and row are never read)
      {.s = shape3x3(1, 24, 16, 45, 20), .head = 8, .preop = true, .pixels = 900},
      {.s = make(1, 6, 37, 9, 5, 5, 1, 2), .head = 2, .preop = true, .pixels = 250},
      {.s = make(1, 5, 35, 12, 4, 3, 1, 3), .head = 0, .preop = true, .pixels = 200},
  };
  for (const ConvCase& c : cases) EXPECT_EQ(check_conv(c, rng, true), 3);  // auto, im2col, reference
}

// Auto: Winograd4 from conv2d_winograd_min_pixels() output pixels and 16 channels each way at 3x3 stride 1 pad 1,
// otherwise (and always with a pixel list) im2col.
// The pixel-list kernels' point order (two counting sorts) against a comparison sort by
// (row, column, index): maps taller than wide and wider than tall, many repeated pixels (a
// resized view's), a single point, none.
TEST(ConvFamily, PixelListOrderIsRowColumnIndex) {
  Rng rng(17);
  for (auto [M, H, W] : {std::tuple<int64_t, int64_t, int64_t>{500, 7, 40}, {500, 40, 7}, {3000, 5, 6}, {1, 1, 1},
                         {0, 3, 3}}) {
    std::vector<int32_t> px(static_cast<size_t>(2 * M));
    for (int64_t m = 0; m < M; ++m) {
      px[2 * m] = static_cast<int32_t>(rng.below(static_cast<uint64_t>(H)));
      px[2 * m + 1] = static_cast<int32_t>(rng.below(static_cast<uint64_t>(W)));
    }
    std::vector<int32_t> want(static_cast<size_t>(M)), got(static_cast<size_t>(M), -1);
    std::iota(want.begin(), want.end(), 0);
    std::sort(want.begin(), want.end(), [&](int32_t a, int32_t b) {
      return std::tuple(px[2 * a], px[2 * a + 1], a) < std::tuple(px[2 * b], px[2 * b + 1], b);
    });
    conv2d_at_point_order(got.data(), px.data(), M, H, W);
    EXPECT_EQ(got, want) << M << " points on " << H << " x " << W;
  }
}

TEST(ConvFamily, AutoTakesWinogradForLargeThreeByThreeConvsOnly) {
  const int32_t px[2] = {0, 0};
  EXPECT_EQ(conv2d_auto_algo(shape3x3(1, 16, 16, 32, 32), {}), ConvAlgo::Winograd4);
  EXPECT_EQ(conv2d_auto_algo(shape3x3(4, 16, 16, 16, 16), {}), ConvAlgo::Winograd4);  // pixels over the batch
  const int64_t P = conv2d_winograd_min_pixels();
  EXPECT_TRUE(P == 384 || P == 1024) << P;  // kernels/conv2d.h: 1024 under AVX-512, else 384
  EXPECT_EQ(conv2d_auto_algo(shape3x3(1, 16, 16, 1, P - 1), {}), ConvAlgo::Im2col);
  EXPECT_EQ(conv2d_auto_algo(shape3x3(1, 16, 16, 1, P), {}), ConvAlgo::Winograd4);
  EXPECT_EQ(conv2d_auto_algo(shape3x3(1, 16, 16, 16, 24), {}), P == 384 ? ConvAlgo::Winograd4 : ConvAlgo::Im2col);
  EXPECT_EQ(conv2d_auto_algo(shape3x3(1, 15, 16, 40, 40), {}), ConvAlgo::Im2col);
  EXPECT_EQ(conv2d_auto_algo(shape3x3(1, 16, 15, 40, 40), {}), ConvAlgo::Im2col);
  EXPECT_EQ(conv2d_auto_algo(make(1, 16, 40, 40, 16, 3, 2, 1), {}), ConvAlgo::Im2col);
  EXPECT_EQ(conv2d_auto_algo(make(1, 16, 40, 40, 16, 3, 1, 0), {}), ConvAlgo::Im2col);
  EXPECT_EQ(conv2d_auto_algo(shape3x3(1, 16, 16, 40, 40), {.pixels = ConvPixels{px, 1}}), ConvAlgo::Im2col);
}

// The property the race-free im2col input gradient rests on: in conv2d_tiling(s, true), bands
// two apart read disjoint input rows (so all even bands, then all odd ones, can scatter at once).
TEST(ConvFamily, Im2colInputGradientBandsTwoApartAreDisjoint) {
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

TEST(ConvFamily, BadShapesAndInputsAreErrorsNamingThem) {
  Tensor buf = Tensor::zeros({4096});
  float* p = buf.data();
  const ConvInput one{.x = p};
  auto forward = [&](const Conv2dShape& s, const ConvInput& in, ConvAlgo a = ConvAlgo::Auto) {
    return test::error_text([&] { conv2d_forward(p, in, p, nullptr, s, a); });
  };
  auto has = [](const std::string& e, const char* what) { return e.find(what) != std::string::npos; };
  EXPECT_TRUE(has(forward(make(1, 3, 2, 2, 4, 5, 1, 0), one), "kernel larger than the padded input: x[1,3,2,2] w[4,3,5,5]"));
  EXPECT_TRUE(has(forward(make(1, 0, 4, 4, 4, 3, 1, 1), one), "sizes must be positive"));
  EXPECT_TRUE(has(forward(make(1, 1, 4, 4, 1, 3, 0, 1), one), "stride must be positive"));
  EXPECT_TRUE(has(forward(make(1, 1, 4, 4, 1, 3, 1, -1), one), "padding must be non-negative"));

  const Conv2dShape s = shape3x3(1, 4, 2, 5, 6);
  EXPECT_TRUE(has(forward(s, {.x = p, .head = p, .head_channels = 4}), "4 channels must split the 4 input channels"));
  EXPECT_TRUE(has(forward(s, {.x = p, .head_channels = 2}), "input part missing"));
  EXPECT_TRUE(has(forward(s, {}), "input part missing"));
  EXPECT_TRUE(has(forward(s, {.x = p, .preop = BnReluPreop{p, nullptr}}), "scale and shift both given"));
  const std::string strided = forward(make(1, 2, 8, 8, 2, 3, 2, 1), one, ConvAlgo::Winograd2);
  EXPECT_TRUE(has(strided, "winograd2 needs a 3x3 kernel, stride 1, padding 1") && has(strided, "x[1,2,8,8]"))
      << strided;

  IntTensor px = IntTensor::zeros({3, 2});
  px[4] = 2, px[5] = 6;  // point 2 at column 6 of a 6-wide map
  const ConvInput at{.x = p, .head = p, .head_channels = 2, .pixels = ConvPixels{px.data(), 3}};
  const std::string outside = test::error_text([&] { conv2d_backward_input({.x = p}, p, p, at, s); });
  EXPECT_TRUE(has(outside, "point 2 at pixel (2, 6) outside the 5 x 6 map")) << outside;
  EXPECT_TRUE(has(forward(make(1, 4, 5, 6, 2, 3, 2, 1), {.x = p, .pixels = ConvPixels{px.data(), 0}}),
                  "one image at stride 1"));
  const ConvInput inside{.x = p, .pixels = ConvPixels{px.data(), 2}};
  EXPECT_TRUE(has(forward(s, inside, ConvAlgo::Winograd4), "a whole output map, got x[1,4,5,6] w[2,4,3,3] stride 1x1 pad "
                                                        "1x1 with a pixel list"));
}
