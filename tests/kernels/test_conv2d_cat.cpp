// conv2d over two channel-stacked inputs against the reference conv of their concatenation:
// the Winograd shapes (read in place) and the others (stacked in scratch), forward, both
// input-gradient parts (accumulating; either may be null) and the weight and bias gradients.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "kernels/concat.h"
#include "kernels/conv2d.h"
#include "kernels/conv2d_cat.h"
#include "tests/support/error_text.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::kernels;

namespace {
double rel_to_max(const Tensor& a, const Tensor& b) {
  double e = 0, mx = 0;
  for (int64_t i = 0; i < a.numel(); ++i) {
    e = std::max(e, std::fabs(static_cast<double>(a[i]) - b[i]));
    mx = std::max(mx, std::fabs(static_cast<double>(b[i])));
  }
  return e / std::max(mx, 1e-30);
}
}  // namespace

TEST(Conv2dCat, MatchesReferenceOfTheConcatenation) {
  Rng rng(1);
  struct Case {
    int64_t N, ca, cb, co, h, w, k, stride;
  };
  // Winograd (3x3/1, >= 1024 px, >= 16 channels), and im2col shapes (small map, 1x1, stride 2).
  for (const Case& c : {Case{1, 16, 24, 20, 40, 37, 3, 1}, Case{2, 8, 16, 16, 24, 23, 3, 1},
                        Case{1, 5, 3, 7, 9, 11, 3, 1}, Case{2, 4, 6, 5, 8, 7, 1, 1}, Case{1, 6, 2, 3, 12, 9, 3, 2}}) {
    const Conv2dShape s{.N = c.N, .Ci = c.ca + c.cb, .H = c.h, .W = c.w, .Co = c.co, .Kh = c.k, .Kw = c.k,
                        .stride_h = c.stride, .stride_w = c.stride, .pad_h = c.k / 2, .pad_w = c.k / 2};
    const int64_t HW = c.h * c.w;
    Tensor xa = test::random_tensor({c.N, c.ca, c.h, c.w}, rng), xb = test::random_tensor({c.N, c.cb, c.h, c.w}, rng);
    Tensor x = Tensor::empty({c.N, s.Ci, c.h, c.w});
    concat_forward(x.data(), xa.data(), xb.data(), c.N, c.ca * HW, c.cb * HW);
    Tensor w = test::random_tensor({c.co, s.Ci, c.k, c.k}, rng), b = test::random_tensor({c.co}, rng);
    Tensor y = Tensor::empty({c.N, c.co, s.Ho(), s.Wo()}), yr = y.clone();
    conv2d_forward_cat(y.data(), xa.data(), xb.data(), c.ca, w.data(), b.data(), s);
    conv2d_forward_reference(yr.data(), x.data(), w.data(), b.data(), s);
    const std::string where = s.str() + " ca " + std::to_string(c.ca);
    const double tol = conv2d_uses_winograd(s) ? 4e-5 : 1e-6;
    EXPECT_LE(rel_to_max(y, yr), tol) << where;

    Tensor dy = test::random_tensor(y.shape(), rng);
    Tensor dxa = test::random_tensor(xa.shape(), rng), dxb = test::random_tensor(xb.shape(), rng);
    Tensor dxr = Tensor::zeros(x.shape());
    const Tensor dxa0 = dxa.clone(), dxb0 = dxb.clone();
    conv2d_backward_input_cat(dxa.data(), dxb.data(), c.ca, dy.data(), w.data(), s);
    conv2d_backward_input_reference(dxr.data(), dy.data(), w.data(), s);
    Tensor dra = Tensor::empty(xa.shape()), drb = Tensor::empty(xb.shape());
    for (int64_t n = 0; n < c.N; ++n) {
      for (int64_t i = 0; i < c.ca * HW; ++i) dra[n * c.ca * HW + i] = dxa0[n * c.ca * HW + i] + dxr[n * s.Ci * HW + i];
      for (int64_t i = 0; i < c.cb * HW; ++i)
        drb[n * c.cb * HW + i] = dxb0[n * c.cb * HW + i] + dxr[(n * s.Ci + c.ca) * HW + i];
    }
    EXPECT_LE(rel_to_max(dxa, dra), tol) << where;
    EXPECT_LE(rel_to_max(dxb, drb), tol) << where;
    Tensor only_b = dxb0.clone();  // a null part is left alone, the other still accumulates
    conv2d_backward_input_cat(nullptr, only_b.data(), c.ca, dy.data(), w.data(), s);
    EXPECT_LE(rel_to_max(only_b, drb), tol) << where;

    Tensor dw = Tensor::zeros(w.shape()), db = Tensor::zeros({c.co}), dwr = dw.clone(), dbr = db.clone();
    conv2d_backward_weight_cat(dw.data(), db.data(), dy.data(), xa.data(), xb.data(), c.ca, s);
    conv2d_backward_weight_reference(dwr.data(), dbr.data(), dy.data(), x.data(), s);
    EXPECT_LE(rel_to_max(dw, dwr), tol) << where;
    EXPECT_LE(rel_to_max(db, dbr), 1e-6) << where;
  }
}

// With an input pre-op on the second part (a BN + ReLU folded in): against the reference conv
// of [xa; max(xb * scale + shift, 0)], and with no first part (ca = 0).
TEST(Conv2dCat, PreopMatchesReferenceOfTheActivatedConcatenation) {
  Rng rng(2);
  for (int64_t ca : {int64_t{0}, int64_t{16}})
    for (auto [h, w] : {std::pair<int64_t, int64_t>{40, 37}, {9, 11}}) {  // Winograd, im2col
      const int64_t cb = 24, co = 20, Ci = ca + cb, HW = h * w;
      const Conv2dShape s{.N = 1, .Ci = Ci, .H = h, .W = w, .Co = co, .Kh = 3, .Kw = 3, .pad_h = 1, .pad_w = 1};
      Tensor xa = test::random_tensor({1, std::max<int64_t>(ca, 1), h, w}, rng), xb = test::random_tensor({1, cb, h, w}, rng);
      Tensor sc = test::random_tensor({cb}, rng, 0.5f, 2.0f), sh = test::random_tensor({cb}, rng, -0.5f, 0.5f);
      Tensor x = Tensor::empty({1, Ci, h, w});
      for (int64_t c = 0; c < Ci; ++c)
        for (int64_t i = 0; i < HW; ++i)
          x[c * HW + i] = c < ca ? xa[c * HW + i] : std::max(xb[(c - ca) * HW + i] * sc[c - ca] + sh[c - ca], 0.0f);
      const ConvInputPreop pre{sc.data(), sh.data(), ca};
      Tensor wt = test::random_tensor({co, Ci, 3, 3}, rng), b = test::random_tensor({co}, rng);
      Tensor y = Tensor::empty({1, co, h, w}), yr = y.clone();
      conv2d_forward_cat(y.data(), xa.data(), xb.data(), ca, wt.data(), b.data(), s, pre);
      conv2d_forward_reference(yr.data(), x.data(), wt.data(), b.data(), s);
      const double tol = conv2d_uses_winograd(s) ? 4e-5 : 1e-6;
      const std::string where = s.str() + " ca " + std::to_string(ca);
      EXPECT_LE(rel_to_max(y, yr), tol) << where;
      Tensor dy = test::random_tensor(y.shape(), rng);
      Tensor dw = Tensor::zeros(wt.shape()), dwr = dw.clone();
      conv2d_backward_weight_cat(dw.data(), nullptr, dy.data(), xa.data(), xb.data(), ca, s, pre);
      conv2d_backward_weight_reference(dwr.data(), nullptr, dy.data(), x.data(), s);
      EXPECT_LE(rel_to_max(dw, dwr), tol) << where;
    }
}

TEST(Conv2dCat, SplitMustLeaveBothPartsChannels) {
  Tensor buf = Tensor::zeros({4096});
  const Conv2dShape s{.N = 1, .Ci = 4, .H = 5, .W = 5, .Co = 2, .Kh = 3, .Kw = 3, .pad_h = 1, .pad_w = 1};
  const std::string e =
      test::error_text([&] { conv2d_forward_cat(buf.data(), buf.data(), buf.data(), 4, buf.data(), nullptr, s); });
  EXPECT_NE(e.find("4 channels must split the 4 input channels"), std::string::npos) << e;
  Tensor sc = Tensor::full({4}, 1.0f);
  const std::string e2 = test::error_text([&] {
    conv2d_forward_cat(buf.data(), buf.data(), buf.data(), 2, buf.data(), nullptr, s, {sc.data(), nullptr, 2});
  });
  EXPECT_NE(e2.find("scale and shift both given"), std::string::npos) << e2;
}
