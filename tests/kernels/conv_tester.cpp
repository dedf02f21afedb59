#include "tests/kernels/conv_tester.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>

#include "tests/kernels/test_conv2d_util.h"
#include "tests/kernels/thread_counts.h"
#include "tests/support/test_support.h"

namespace comac::test {

using kernels::ConvAlgo;

namespace {
constexpr ConvAlgo kAlgos[] = {ConvAlgo::Auto, ConvAlgo::Im2col, ConvAlgo::Winograd4, ConvAlgo::Winograd2,
                               ConvAlgo::Direct, ConvAlgo::Reference};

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

// A case's tensors, the starting values of the accumulated gradients, and the oracle.
struct Data {
  explicit Data(const ConvCase& cc) : c(cc) {}
  const ConvCase& c;
  Tensor head, x, scale, shift, w, b, dy;
  IntTensor px;
  Tensor dhead0, dx0, dw0, db0;        // what the gradients accumulate onto
  Tensor y_o, dhead_o, dx_o, dw_o, db_o;  // the oracle (gradients: increments)

  kernels::ConvInput input() const {
    kernels::ConvInput in{.x = x.data(), .head = c.head ? head.data() : nullptr, .head_channels = c.head};
    if (c.preop) in.preop = kernels::BnReluPreop{scale.data(), shift.data()};
    if (c.pixels >= 0) in.pixels = kernels::ConvPixels{px.data(), c.pixels};
    return in;
  }
};

// The part shapes [N, channels, H, W] (at least one channel, so that a buffer exists).
Shape part_shape(const kernels::Conv2dShape& s, int64_t channels) {
  return {s.N, std::max<int64_t>(channels, 1), s.H, s.W};
}

Data make_data(const ConvCase& c, Rng& rng) {
  const kernels::Conv2dShape& s = c.s;
  const int64_t cx = s.Ci - c.head, HW = s.H * s.W;
  Data d(c);
  d.head = random_tensor(part_shape(s, c.head), rng), d.x = random_tensor(part_shape(s, cx), rng);
  d.scale = random_tensor({cx}, rng, 0.5f, 2.0f), d.shift = random_tensor({cx}, rng, -0.5f, 0.5f);
  d.w = random_tensor({s.Co, s.Ci, s.Kh, s.Kw}, rng), d.b = random_tensor({s.Co}, rng);
  if (c.pixels >= 0) d.px = pick_pixels(c.pixels, s.H, s.W, rng);
  const Shape ys = c.pixels >= 0 ? Shape{c.pixels, s.Co} : Shape{s.N, s.Co, s.Ho(), s.Wo()};
  d.dy = random_tensor(ys, rng);
  d.dhead0 = random_tensor(d.head.shape(), rng), d.dx0 = random_tensor(d.x.shape(), rng);
  d.dw0 = random_tensor(d.w.shape(), rng), d.db0 = random_tensor({s.Co}, rng);

  // The oracle's input, [head; pre(x)], and dy on the whole map.
  Tensor stacked = Tensor::empty({s.N, s.Ci, s.H, s.W});
  for (int64_t n = 0; n < s.N; ++n)
    for (int64_t ch = 0; ch < s.Ci; ++ch)
      for (int64_t i = 0; i < HW; ++i) {
        float v = ch < c.head ? d.head[(n * c.head + ch) * HW + i] : d.x[(n * cx + ch - c.head) * HW + i];
        if (c.preop && ch >= c.head) v = std::max(v * d.scale[ch - c.head] + d.shift[ch - c.head], 0.0f);
        stacked[(n * s.Ci + ch) * HW + i] = v;
      }
  // Pixel (r, c) is output (r, c) of the whole map (stride 1; the cases keep Ho >= H, Wo >= W).
  const int64_t Wo = s.Wo(), HoWo = s.Ho() * Wo;
  Tensor dymap = d.dy;
  if (c.pixels >= 0) {
    dymap = Tensor::zeros({1, s.Co, s.Ho(), Wo});
    for (int64_t m = 0; m < c.pixels; ++m)
      for (int64_t co = 0; co < s.Co; ++co)
        dymap[co * HoWo + d.px[2 * m] * Wo + d.px[2 * m + 1]] += d.dy[m * s.Co + co];
  }
  const kernels::ConvInput whole{.x = stacked.data()};
  Tensor ymap = Tensor::empty({s.N, s.Co, s.Ho(), s.Wo()});
  kernels::conv2d_forward(ymap.data(), whole, d.w.data(), c.bias ? d.b.data() : nullptr, s, ConvAlgo::Reference);
  d.y_o = ymap;
  if (c.pixels >= 0) {
    d.y_o = Tensor::empty(ys);
    for (int64_t m = 0; m < c.pixels; ++m)
      for (int64_t co = 0; co < s.Co; ++co) d.y_o[m * s.Co + co] = ymap[co * HoWo + d.px[2 * m] * Wo + d.px[2 * m + 1]];
  }
  Tensor dstacked = Tensor::zeros(stacked.shape());
  kernels::conv2d_backward_input({.x = dstacked.data()}, dymap.data(), d.w.data(), whole, s, ConvAlgo::Reference);
  d.dhead_o = Tensor::zeros(d.head.shape()), d.dx_o = Tensor::zeros(d.x.shape());
  for (int64_t n = 0; n < s.N; ++n)
    for (int64_t ch = 0; ch < s.Ci; ++ch)
      for (int64_t i = 0; i < HW; ++i) {
        const float g = dstacked[(n * s.Ci + ch) * HW + i];
        if (ch < c.head) d.dhead_o[(n * c.head + ch) * HW + i] = g;
        else d.dx_o[(n * cx + ch - c.head) * HW + i] = g;
      }
  d.dw_o = Tensor::zeros(d.w.shape()), d.db_o = Tensor::zeros({s.Co});
  kernels::conv2d_backward_weight(d.dw_o.data(), d.db_o.data(), dymap.data(), whole, s, ConvAlgo::Reference);
  return d;
}

struct Out {
  Tensor y, dhead, dx, dw, db;  // gradients: increments over the starting values
};
Tensor minus(Tensor a, const Tensor& b) {
  for (int64_t i = 0; i < a.numel(); ++i) a[i] -= b[i];
  return a;
}

// One algorithm over the case: forward, input gradient of the given parts, weight gradient.
Out run(const Data& d, ConvAlgo a, bool want_head = true, bool want_x = true) {
  const ConvCase& c = d.c;
  const kernels::ConvInput in = d.input();
  Out o;
  Guarded y(d.y_o.shape(), nullptr);
  kernels::conv2d_forward(y.data(), in, d.w.data(), c.bias ? d.b.data() : nullptr, c.s, a);
  EXPECT_TRUE(y.guards_intact()) << "forward wrote outside y";
  o.y = y.interior();
  Guarded gh(d.head.shape(), &d.dhead0), gx(d.x.shape(), &d.dx0);
  kernels::conv2d_backward_input({.x = want_x ? gx.data() : nullptr, .head = c.head && want_head ? gh.data() : nullptr},
                                 d.dy.data(), d.w.data(), in, c.s, a);
  EXPECT_TRUE(gh.guards_intact() && gx.guards_intact()) << "input gradient wrote outside its part";
  o.dhead = minus(gh.interior(), d.dhead0), o.dx = minus(gx.interior(), d.dx0);
  Guarded gw(d.w.shape(), &d.dw0), gb(Shape{c.s.Co}, &d.db0);
  kernels::conv2d_backward_weight(gw.data(), c.bias ? gb.data() : nullptr, d.dy.data(), in, c.s, a);
  EXPECT_TRUE(gw.guards_intact() && gb.guards_intact()) << "weight gradient wrote outside dw or db";
  o.dw = minus(gw.interior(), d.dw0), o.db = minus(gb.interior(), d.db0);
  return o;
}

void expect_same_bits(const Out& a, const Out& b, const char* what) {
  EXPECT_TRUE(bitwise_equal(a.y, b.y)) << what << ": forward";
  EXPECT_TRUE(bitwise_equal(a.dhead, b.dhead)) << what << ": head gradient";
  EXPECT_TRUE(bitwise_equal(a.dx, b.dx)) << what << ": x gradient";
  EXPECT_TRUE(bitwise_equal(a.dw, b.dw)) << what << ": weight gradient";
  EXPECT_TRUE(bitwise_equal(a.db, b.db)) << what << ": bias gradient";
}
}  // namespace

std::string ConvCase::str() const {
  return s.str() + " head " + std::to_string(head) + (preop ? " preop" : "") +
         (pixels >= 0 ? " pixels " + std::to_string(pixels) : "") + (bias ? "" : " no bias");
}

double conv_tolerance(ConvAlgo a) {
  switch (a) {
    case ConvAlgo::Winograd4: return 4e-5;
    case ConvAlgo::Winograd2: return 4e-6;
    default: return 1e-5;  // im2col, reference: increments over O(1) starting values round at ~1e-6 on 1x1 maps
  }
}

ConvCase conv_case_kind(const kernels::Conv2dShape& s, int kind, bool bias) {
  const bool two = kind % 2 == 1 && s.Ci >= 2;
  return {.s = s, .head = two ? std::max<int64_t>(1, s.Ci / 3) : 0, .preop = kind % 4 >= 2, .bias = bias};
}

int check_conv(const ConvCase& c, Rng& rng, bool threads) {
  SCOPED_TRACE(c.str());
  if (c.pixels >= 0 && (c.s.Ho() < c.s.H || c.s.Wo() < c.s.W)) {
    ADD_FAILURE() << "a pixel-list case needs an output map at least the input's size (the oracle reads it there)";
    return 0;
  }
  const Data d = make_data(c, rng);
  const kernels::ConvInput in = d.input();
  std::map<ConvAlgo, Out> outs;
  // Smaller configuration under emulation: the Reference algorithm is not run again as a
  // candidate (it is the oracle, a scalar loop nest that qemu runs some 30x slower than native
  // code, and 78% of these tests' time natively); it still counts as checked.
  const bool skip_reference = under_emulation();
  int counted = 0;
  for (ConvAlgo a : kAlgos) {
    if (!kernels::conv2d_algo_applies(a, c.s, in)) continue;
    if (a == ConvAlgo::Reference && skip_reference) {
      ++counted;
      continue;
    }
    SCOPED_TRACE(kernels::conv_algo_name(a));
    const Out o = run(d, a);
    const double tol = conv_tolerance(a == ConvAlgo::Auto ? kernels::conv2d_auto_algo(c.s, in) : a);
    EXPECT_LE(rel_to_max(o.y, d.y_o), tol) << "forward";
    EXPECT_LE(rel_to_max(o.dx, d.dx_o), tol) << "input gradient, x part";
    if (c.head) {
      EXPECT_LE(rel_to_max(o.dhead, d.dhead_o), tol) << "input gradient, head part";
    }
    EXPECT_LE(rel_to_max(o.dw, d.dw_o), tol) << "weight gradient";
    if (c.bias) {
      EXPECT_LE(rel_to_max(o.db, d.db_o), 1e-5) << "bias gradient";
    }
    if (c.head) {  // one part's gradient alone: the same bits, the other part left alone
      const Out only_x = run(d, a, false, true), only_head = run(d, a, true, false);
      EXPECT_TRUE(bitwise_equal(only_x.dx, o.dx) && bitwise_equal(only_head.dhead, o.dhead)) << "one part alone";
      EXPECT_TRUE(bitwise_equal(only_x.dhead, Tensor::zeros(o.dhead.shape()))) << "a null head part was written";
      EXPECT_TRUE(bitwise_equal(only_head.dx, Tensor::zeros(o.dx.shape()))) << "a null x part was written";
    }
    if (threads) expect_same_bits(at_threads(1, [&] { return run(d, a); }), at_threads(2, [&] { return run(d, a); }),
                                  "1 vs 2 threads");
    outs.emplace(a, o);
  }
  const ConvAlgo picked = kernels::conv2d_auto_algo(c.s, in);
  EXPECT_NE(picked, ConvAlgo::Auto);
  if (outs.count(picked)) expect_same_bits(outs.at(ConvAlgo::Auto), outs.at(picked), "auto vs the algorithm it names");
  return static_cast<int>(outs.size()) + counted;
}

}  // namespace comac::test
