// conv_transpose2d (2x2, stride 2) fast kernels against the direct-loop references, with NaN
// sentinels around the outputs, sizes swept around the band height and the weight-gradient
// groups; bit-identical at 1 and 2 threads; a hand-computed case for the weight layout.
#include <gtest/gtest.h>

#include "kernels/conv_transpose2d.h"
#include "tensor/error.h"
#include "tensor/threads.h"
#include "tests/kernels/test_conv2d_util.h"

using namespace comac;
using namespace comac::kernels;
using comac::test::Guarded;

namespace {

void check_against_reference(const ConvTranspose2dShape& s, Rng& rng, bool bias = true) {
  SCOPED_TRACE(s.str());
  const Shape xs{s.N, s.Ci, s.H, s.W}, ws{s.Ci, s.Co, 2, 2}, ys{s.N, s.Co, s.Ho(), s.Wo()};
  Tensor x = test::random_tensor(xs, rng), w = test::random_tensor(ws, rng), b = test::random_tensor({s.Co}, rng);
  Tensor dy = test::random_tensor(ys, rng);
  const double pix = static_cast<double>(s.N * s.H * s.W);

  Guarded y(ys, nullptr);
  Tensor yr = Tensor::empty(ys);
  conv_transpose2d_forward(y.data(), x.data(), w.data(), bias ? b.data() : nullptr, s);
  conv_transpose2d_forward_reference(yr.data(), x.data(), w.data(), bias ? b.data() : nullptr, s);
  EXPECT_TRUE(y.guards_intact()) << "forward wrote outside y";
  EXPECT_LE(test::max_scaled_error(y.interior(), yr, 1e-6 * s.Ci, 1e-5), 1.0) << "forward";

  Tensor dx0 = test::random_tensor(xs, rng);
  Guarded dx(xs, &dx0);
  Tensor dxr = dx0.clone();
  conv_transpose2d_backward_input(dx.data(), dy.data(), w.data(), s);
  conv_transpose2d_backward_input_reference(dxr.data(), dy.data(), w.data(), s);
  EXPECT_TRUE(dx.guards_intact()) << "backward_input wrote outside dx";
  EXPECT_LE(test::max_scaled_error(dx.interior(), dxr, 4e-6 * s.Co, 1e-5), 1.0) << "backward_input";

  Tensor dw0 = test::random_tensor(ws, rng), db0 = test::random_tensor({s.Co}, rng);
  Guarded dw(ws, &dw0), db(Shape{s.Co}, &db0);
  Tensor dwr = dw0.clone(), dbr = db0.clone();
  conv_transpose2d_backward_weight(dw.data(), bias ? db.data() : nullptr, dy.data(), x.data(), s);
  conv_transpose2d_backward_weight_reference(dwr.data(), bias ? dbr.data() : nullptr, dy.data(), x.data(), s);
  EXPECT_TRUE(dw.guards_intact()) << "backward_weight wrote outside dw";
  EXPECT_TRUE(db.guards_intact()) << "backward_weight wrote outside db";
  EXPECT_LE(test::max_scaled_error(dw.interior(), dwr, 1e-6 * pix + 1e-6, 1e-5), 1.0) << "backward_weight";
  EXPECT_LE(test::max_scaled_error(db.interior(), dbr, 4e-6 * pix + 1e-6, 1e-5), 1.0) << "backward bias";
  if (!bias) {
    EXPECT_TRUE(test::bitwise_equal(db.interior(), db0)) << "db touched with db == nullptr";
  }
}

ConvTranspose2dShape make(int64_t N, int64_t Ci, int64_t H, int64_t W, int64_t Co) {
  return {.N = N, .Ci = Ci, .H = H, .W = W, .Co = Co};
}

}  // namespace

TEST(ConvTranspose2d, FastMatchesReferenceOnSmallShapes) {
  Rng rng(31);
  for (auto [H, W] : {std::pair<int64_t, int64_t>{1, 1}, {5, 7}, {4, 9}, {13, 3}})
    for (auto [Ci, Co] : {std::pair<int64_t, int64_t>{1, 1}, {3, 5}, {16, 17}, {17, 64}})
      for (int64_t N : {1, 2}) check_against_reference(make(N, Ci, H, W, Co), rng, (H + Ci) % 2 == 0);
}

// Co = 64, W = 16: bands of 16 input rows (the [4 Co, P] tap matrix is 64K floats); heights
// under / at / over one band and over two; 2 images x 3 bands in 6 weight-gradient runs;
// 128 -> 64 at 64 channels (the decoder's widths).
TEST(ConvTranspose2d, FastMatchesReferenceAroundBlockingEdges) {
  Rng rng(32);
  ASSERT_EQ(conv_transpose2d_tiling(make(1, 8, 16, 16, 64)).rows, 16);
  for (int64_t H : {15, 16, 17, 33}) {
    const ConvTranspose2dShape s = make(1, 8, H, 16, 64);
    EXPECT_EQ(conv_transpose2d_tiling(s).bands, (H + 15) / 16);
    check_against_reference(s, rng);
  }
  const ConvTranspose2dShape s = make(2, 9, 40, 16, 64);
  EXPECT_EQ(conv_transpose2d_tiling(s).bands, 3);
  EXPECT_EQ(conv_transpose2d_tiling(s).groups, 6);
  check_against_reference(s, rng);
  check_against_reference(make(1, 128, 9, 20, 64), rng, false);
}

TEST(ConvTranspose2d, BitIdenticalAtOneAndTwoThreads) {
  Rng rng(33);
  const ConvTranspose2dShape s = make(2, 9, 40, 16, 64);
  const Shape xs{s.N, s.Ci, s.H, s.W}, ws{s.Ci, s.Co, 2, 2}, ys{s.N, s.Co, s.Ho(), s.Wo()};
  Tensor x = test::random_tensor(xs, rng), w = test::random_tensor(ws, rng), b = test::random_tensor({s.Co}, rng);
  Tensor dy = test::random_tensor(ys, rng);
  Tensor out[2][4];
  for (int t = 1; t <= 2; ++t) {
    set_num_threads(t);
    Tensor y = Tensor::empty(ys), dx = Tensor::zeros(xs), dw = Tensor::zeros(ws), db = Tensor::zeros({s.Co});
    conv_transpose2d_forward(y.data(), x.data(), w.data(), b.data(), s);
    conv_transpose2d_backward_input(dx.data(), dy.data(), w.data(), s);
    conv_transpose2d_backward_weight(dw.data(), db.data(), dy.data(), x.data(), s);
    out[t - 1][0] = y;
    out[t - 1][1] = dx;
    out[t - 1][2] = dw;
    out[t - 1][3] = db;
  }
  set_num_threads(2);
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(test::bitwise_equal(out[0][i], out[1][i])) << "output " << i;
}

// One input pixel, one channel in and out: each output pixel of the 2x2 block is x * w[a, b] + bias,
// with w laid out [Ci, Co, kh, kw] as in PyTorch.
TEST(ConvTranspose2d, HandComputedSinglePixel) {
  const ConvTranspose2dShape s = make(1, 2, 1, 1, 1);
  const float x[2] = {2.0f, -1.0f};
  const float w[8] = {1, 2, 3, 4, 10, 20, 30, 40};  // w[ci=0] = [[1,2],[3,4]], w[ci=1] = [[10,20],[30,40]]
  const float bias[1] = {0.5f};
  float y[4];
  conv_transpose2d_forward(y, x, w, bias, s);
  EXPECT_FLOAT_EQ(y[0], 2 * 1 - 10 + 0.5f);
  EXPECT_FLOAT_EQ(y[1], 2 * 2 - 20 + 0.5f);
  EXPECT_FLOAT_EQ(y[2], 2 * 3 - 30 + 0.5f);
  EXPECT_FLOAT_EQ(y[3], 2 * 4 - 40 + 0.5f);
}

TEST(ConvTranspose2d, BadShapeIsAnErrorNamingTheShape) {
  float d[4] = {};
  try {
    conv_transpose2d_forward(d, d, d, nullptr, make(1, 3, 0, 4, 2));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("x[1,3,0,4] w[3,2,2,2]"), std::string::npos) << e.what();
  }
}
