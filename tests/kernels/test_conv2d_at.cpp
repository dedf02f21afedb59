// The conv evaluated at chosen pixels (kernels/conv2d_at.h) against two independent oracles:
// its own direct-loop reference, and the full-map reference conv (conv2d_forward_reference of
// the concatenation) read at those pixels. Backward: the full-map reference input and weight
// gradients of a dy that is zero except at the pixels (duplicates summed). Shapes cover
// pixels on every border, repeated pixels, more than one point block and channel chunk, a
// chunk straddling the split, ca = 0, a pre-op, 1x1 and 3x3, and bits at 1 and 2 threads.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "kernels/concat.h"
#include "kernels/conv2d.h"
#include "kernels/conv2d_at.h"
#include "tests/kernels/thread_counts.h"
#include "tests/support/error_text.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::kernels;

namespace {
struct Case {
  int64_t ca, cb, co, h, w, k, M;
  bool preop;
};

// M pixels: the four corners and edge midpoints first, one repeated, the rest random.
IntTensor pick_pixels(int64_t M, int64_t h, int64_t w, Rng& rng) {
  IntTensor px = IntTensor::empty({M, 2});
  const int32_t fixed[][2] = {{0, 0}, {0, int32_t(w - 1)}, {int32_t(h - 1), 0}, {int32_t(h - 1), int32_t(w - 1)},
                              {0, int32_t(w / 2)}, {int32_t(h / 2), 0}, {0, 0}};
  for (int64_t m = 0; m < M; ++m) {
    if (m < 7) {
      px[2 * m] = fixed[m][0], px[2 * m + 1] = fixed[m][1];
    } else {
      px[2 * m] = static_cast<int32_t>(rng.below(static_cast<uint64_t>(h)));
      px[2 * m + 1] = static_cast<int32_t>(rng.below(static_cast<uint64_t>(w)));
    }
  }
  return px;
}
}  // namespace

TEST(Conv2dAt, MatchesTheFullMapConvAtThePixels) {
  Rng rng(11);
  for (const Case& c : {Case{16, 24, 20, 13, 17, 3, 300, true}, Case{0, 40, 9, 8, 9, 3, 40, true},
                        Case{5, 3, 7, 9, 11, 3, 600, false}, Case{4, 6, 5, 8, 7, 1, 30, false}}) {
    const int64_t Ci = c.ca + c.cb, HW = c.h * c.w;
    const Conv2dShape s{.N = 1, .Ci = Ci, .H = c.h, .W = c.w, .Co = c.co, .Kh = c.k, .Kw = c.k, .pad_h = c.k / 2,
                        .pad_w = c.k / 2};
    Tensor xa = test::random_tensor({std::max<int64_t>(c.ca, 1), c.h, c.w}, rng);
    Tensor xb = test::random_tensor({c.cb, c.h, c.w}, rng);
    Tensor sc = test::random_tensor({c.cb}, rng, 0.5f, 2.0f), sh = test::random_tensor({c.cb}, rng, -0.5f, 0.5f);
    const ConvInputPreop pre = c.preop ? ConvInputPreop{sc.data(), sh.data(), c.ca} : ConvInputPreop{};
    Tensor x = Tensor::empty({1, Ci, c.h, c.w});  // the full-map oracle's input
    for (int64_t ch = 0; ch < Ci; ++ch)
      for (int64_t i = 0; i < HW; ++i)
        x[ch * HW + i] = ch < c.ca ? xa[ch * HW + i]
                         : c.preop ? std::max(xb[(ch - c.ca) * HW + i] * sc[ch - c.ca] + sh[ch - c.ca], 0.0f)
                                   : xb[(ch - c.ca) * HW + i];
    Tensor w = test::random_tensor({c.co, Ci, c.k, c.k}, rng), b = test::random_tensor({c.co}, rng);
    const IntTensor px = pick_pixels(c.M, c.h, c.w, rng);
    const std::string where = s.str() + " ca " + std::to_string(c.ca) + " M " + std::to_string(c.M);

    Tensor ymap = Tensor::empty({1, c.co, c.h, c.w});
    conv2d_forward_reference(ymap.data(), x.data(), w.data(), b.data(), s);
    Tensor yo = Tensor::empty({c.M, c.co});
    for (int64_t m = 0; m < c.M; ++m)
      for (int64_t co = 0; co < c.co; ++co) yo[m * c.co + co] = ymap[co * HW + px[2 * m] * c.w + px[2 * m + 1]];
    Tensor y = Tensor::empty({c.M, c.co}), yr = y.clone();
    conv2d_at_forward(y.data(), xa.data(), xb.data(), c.ca, w.data(), b.data(), px.data(), c.M, s, pre);
    conv2d_at_forward_reference(yr.data(), xa.data(), xb.data(), c.ca, w.data(), b.data(), px.data(), c.M, s, pre);
    EXPECT_LE(test::max_scaled_error(y, yo, 1e-5, 1e-5), 1.0) << where;
    EXPECT_LE(test::max_scaled_error(yr, yo, 1e-6, 1e-6), 1.0) << where;

    // dy at the pixels, as a full-map gradient (repeated pixels add up).
    Tensor dy = test::random_tensor({c.M, c.co}, rng), dymap = Tensor::zeros({1, c.co, c.h, c.w});
    for (int64_t m = 0; m < c.M; ++m)
      for (int64_t co = 0; co < c.co; ++co) dymap[co * HW + px[2 * m] * c.w + px[2 * m + 1]] += dy[m * c.co + co];
    Tensor dx_map = Tensor::zeros(x.shape());
    conv2d_backward_input_reference(dx_map.data(), dymap.data(), w.data(), s);
    Tensor dxa = test::random_tensor(xa.shape(), rng), dxb = test::random_tensor(xb.shape(), rng);
    Tensor dxa_o = dxa.clone(), dxb_o = dxb.clone(), dxa_r = dxa.clone(), dxb_r = dxb.clone();
    for (int64_t i = 0; i < c.ca * HW; ++i) dxa_o[i] += dx_map[i];
    for (int64_t i = 0; i < c.cb * HW; ++i) dxb_o[i] += dx_map[c.ca * HW + i];
    conv2d_at_backward_input(c.ca ? dxa.data() : nullptr, dxb.data(), c.ca, dy.data(), w.data(), px.data(), c.M, s);
    conv2d_at_backward_input_reference(c.ca ? dxa_r.data() : nullptr, dxb_r.data(), c.ca, dy.data(), w.data(),
                                       px.data(), c.M, s);
    EXPECT_LE(test::max_scaled_error(dxa, dxa_o, 1e-5, 1e-5), 1.0) << where;
    EXPECT_LE(test::max_scaled_error(dxb, dxb_o, 1e-5, 1e-5), 1.0) << where;
    EXPECT_LE(test::max_scaled_error(dxb_r, dxb_o, 1e-5, 1e-5), 1.0) << where;
    Tensor only_b = xb.clone(), only_b_o = xb.clone();  // a null part is left alone
    for (int64_t i = 0; i < c.cb * HW; ++i) only_b_o[i] += dx_map[c.ca * HW + i];
    conv2d_at_backward_input(nullptr, only_b.data(), c.ca, dy.data(), w.data(), px.data(), c.M, s);
    EXPECT_LE(test::max_scaled_error(only_b, only_b_o, 1e-5, 1e-5), 1.0) << where;

    Tensor dw = test::random_tensor(w.shape(), rng), db = test::random_tensor({c.co}, rng);
    Tensor dw_o = dw.clone(), db_o = db.clone(), dw_r = dw.clone(), db_r = db.clone();
    conv2d_backward_weight_reference(dw_o.data(), db_o.data(), dymap.data(), x.data(), s);
    conv2d_at_backward_weight(dw.data(), db.data(), dy.data(), xa.data(), xb.data(), c.ca, px.data(), c.M, s, pre);
    conv2d_at_backward_weight_reference(dw_r.data(), db_r.data(), dy.data(), xa.data(), xb.data(), c.ca, px.data(),
                                        c.M, s, pre);
    EXPECT_LE(test::max_scaled_error(dw, dw_o, 1e-4, 1e-5), 1.0) << where;
    EXPECT_LE(test::max_scaled_error(db, db_o, 1e-5, 1e-5), 1.0) << where;
    EXPECT_LE(test::max_scaled_error(dw_r, dw_o, 1e-5, 1e-5), 1.0) << where;
  }
}

TEST(Conv2dAt, SameBitsAtOneAndTwoThreads) {
  Rng rng(12);
  const int64_t ca = 16, cb = 40, co = 24, h = 30, w = 41, M = 1500;
  const Conv2dShape s{.N = 1, .Ci = ca + cb, .H = h, .W = w, .Co = co, .Kh = 3, .Kw = 3, .pad_h = 1, .pad_w = 1};
  Tensor xa = test::random_tensor({ca, h, w}, rng), xb = test::random_tensor({cb, h, w}, rng);
  Tensor sc = test::random_tensor({cb}, rng, 0.5f, 2.0f), sh = test::random_tensor({cb}, rng, -0.5f, 0.5f);
  Tensor wt = test::random_tensor({co, ca + cb, 3, 3}, rng), b = test::random_tensor({co}, rng);
  Tensor dy = test::random_tensor({M, co}, rng);
  const IntTensor px = pick_pixels(M, h, w, rng);
  const ConvInputPreop pre{sc.data(), sh.data(), ca};
  auto run = [&] {
    Tensor y = Tensor::empty({M, co}), dxa = Tensor::zeros({ca, h, w}), dxb = Tensor::zeros({cb, h, w});
    Tensor dw = Tensor::zeros(wt.shape()), db = Tensor::zeros({co});
    conv2d_at_forward(y.data(), xa.data(), xb.data(), ca, wt.data(), b.data(), px.data(), M, s, pre);
    conv2d_at_backward_input(dxa.data(), dxb.data(), ca, dy.data(), wt.data(), px.data(), M, s);
    conv2d_at_backward_weight(dw.data(), db.data(), dy.data(), xa.data(), xb.data(), ca, px.data(), M, s, pre);
    return std::vector<Tensor>{y, dxa, dxb, dw, db};
  };
  const auto one = test::at_threads(1, run), two = test::at_threads(2, run);
  for (size_t i = 0; i < one.size(); ++i) EXPECT_TRUE(test::bitwise_equal(one[i], two[i])) << "output " << i;
}

TEST(Conv2dAt, PixelOutsideTheMapIsAnErrorNamingThePoint) {
  Tensor buf = Tensor::zeros({4096});
  const Conv2dShape s{.N = 1, .Ci = 4, .H = 5, .W = 6, .Co = 2, .Kh = 3, .Kw = 3, .pad_h = 1, .pad_w = 1};
  IntTensor px = IntTensor::zeros({3, 2});
  px[4] = 2, px[5] = 6;  // point 2 at column 6 of a 6-wide map
  const std::string e = test::error_text(
      [&] { conv2d_at_forward(buf.data(), buf.data(), buf.data(), 2, buf.data(), nullptr, px.data(), 3, s); });
  EXPECT_NE(e.find("point 2 at pixel (2, 6) outside the 5 x 6 map"), std::string::npos) << e;
  Conv2dShape strided = s;
  strided.stride_h = strided.stride_w = 2;
  const std::string e2 = test::error_text(
      [&] { conv2d_at_forward(buf.data(), buf.data(), buf.data(), 2, buf.data(), nullptr, px.data(), 0, strided); });
  EXPECT_NE(e2.find("one image at stride 1"), std::string::npos) << e2;
}
