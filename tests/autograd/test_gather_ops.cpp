#include <gtest/gtest.h>

#include "autograd/gradcheck.h"
#include "autograd/ops/gather.h"
#include "autograd/ops/softmax.h"
#include "autograd/tape.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::ag;

TEST(Gradcheck, GatherPixelsWithSharedPixels) {
  Rng rng(1);
  Tensor x = test::random_tensor({1, 3, 4, 5}, rng);
  IntTensor pix = IntTensor::empty({6, 2});
  const int32_t rc[12] = {0, 0, 3, 4, 1, 2, 3, 4, 2, 0, 1, 2};  // (3, 4) and (1, 2) read twice
  for (int i = 0; i < 12; ++i) pix[i] = rc[i];
  GradcheckResult r = gradcheck([&](const std::vector<Var>& v) { return gather_pixels(v[0], pix); }, {x});
  EXPECT_TRUE(r.ok) << r.worst;
}

TEST(Gradcheck, NchwToRowsIntoCrossEntropy) {
  // The toy task's dense loss: logits [N, C, H, W] -> rows [N H W, C] -> CE per pixel.
  Rng rng(2);
  Tensor x = test::random_tensor({2, 3, 3, 4}, rng, -2, 2);
  IntTensor y = IntTensor::empty({24});
  for (int i = 0; i < 24; ++i) y[i] = i % 5 == 4 ? -100 : i % 3;
  GradcheckResult r = gradcheck([](const std::vector<Var>& v) { return nchw_to_rows(v[0]); }, {x});
  EXPECT_TRUE(r.ok) << r.worst;
  r = gradcheck([&](const std::vector<Var>& v) { return cross_entropy(nchw_to_rows(v[0]), y); }, {x});
  EXPECT_TRUE(r.ok) << r.worst;
}

TEST(GatherOps, LayoutAndErrors) {
  Rng rng(3);
  Tensor x = test::random_tensor({1, 2, 3, 4}, rng);
  Var rows = nchw_to_rows(Var(x));
  ASSERT_EQ(rows.shape(), (Shape{12, 2}));
  EXPECT_EQ(rows.value().at(7, 1), x.at(0, 1, 1, 3));  // pixel 7 = (1, 3)
  IntTensor pix = IntTensor::empty({1, 2});
  pix[0] = 1;
  pix[1] = 3;
  EXPECT_EQ(gather_pixels(Var(x), pix).value().at(0, 1), x.at(0, 1, 1, 3));
  pix[1] = 4;  // col 4 of a 4-col image
  try {
    gather_pixels(Var(x), pix);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("col 4"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("3 rows x 4 cols"), std::string::npos) << e.what();
  }
  try {
    gather_pixels(Var(Tensor::zeros({2, 2, 3, 4})), pix);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("[2, 2, 3, 4]"), std::string::npos) << e.what();
  }
  EXPECT_THROW(gather_pixels(Var(x), IntTensor::zeros({3})), Error);
}
