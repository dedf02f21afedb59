#include <gtest/gtest.h>

#include "autograd/gradcheck.h"
#include "autograd/ops/basic.h"
#include "autograd/tape.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::ag;

namespace {
void expect_gradcheck(const VarFunction& f, const std::vector<Tensor>& in, GradcheckOptions opt = {}) {
  GradcheckResult r = gradcheck(f, in, opt);
  EXPECT_TRUE(r.ok) << r.worst << " (max abs error " << r.max_abs_error << ")";
  EXPECT_GT(r.checked, 0);
}
}  // namespace

TEST(Gradcheck, ElementwiseAndReductions) {
  Rng rng(1);
  Tensor a = test::random_tensor({3, 4}, rng), b = test::random_tensor({3, 4}, rng);
  expect_gradcheck([](const std::vector<Var>& v) { return add(v[0], v[1]); }, {a, b});
  expect_gradcheck([](const std::vector<Var>& v) { return sub(v[0], v[1]); }, {a, b});
  expect_gradcheck([](const std::vector<Var>& v) { return mul(v[0], v[1]); }, {a, b});
  expect_gradcheck([](const std::vector<Var>& v) { return scale(v[0], -2.5f); }, {a});
  expect_gradcheck([](const std::vector<Var>& v) { return sum(mul(v[0], v[0])); }, {a});
  expect_gradcheck([](const std::vector<Var>& v) { return mean(v[0]); }, {a});
}

TEST(Gradcheck, LinearMatmulGather) {
  Rng rng(2);
  Tensor x = test::random_tensor({5, 3}, rng), w = test::random_tensor({4, 3}, rng),
         b = test::random_tensor({4}, rng), m = test::random_tensor({3, 6}, rng);
  expect_gradcheck([](const std::vector<Var>& v) { return linear(v[0], v[1], v[2]); }, {x, w, b});
  expect_gradcheck([](const std::vector<Var>& v) { return linear(v[0], v[1], Var()); }, {x, w});
  expect_gradcheck([](const std::vector<Var>& v) { return matmul(v[0], v[1]); }, {x, m});
  IntTensor idx = IntTensor::empty({6});
  int picks[6] = {4, 0, -1, 4, 2, 2};  // repeats accumulate, -1 is a zero row
  for (int i = 0; i < 6; ++i) idx[i] = picks[i];
  expect_gradcheck([idx](const std::vector<Var>& v) { return gather_rows(v[0], idx); }, {x});
}

TEST(Tape, SharedSubexpressionAccumulates) {
  // y = sum(a*a + a): dy/da = 2a + 1, a used three times through two paths.
  Tensor a = Tensor::empty({3});
  a[0] = 1;
  a[1] = -2;
  a[2] = 0.5f;
  Var va(a, true);
  Var y = sum(add(mul(va, va), va));
  tape().backward(y);
  for (int i = 0; i < 3; ++i) EXPECT_FLOAT_EQ(va.grad()[i], 2 * a[i] + 1);
  EXPECT_EQ(tape().size(), 0u) << "backward consumes the tape";
}

TEST(Tape, NoGradRecordsNothingAndErrorsAreClear) {
  Var a(Tensor::full({2}, 1.0f), true);
  {
    NoGradGuard g;
    Var y = mul(a, a);
    EXPECT_FALSE(y.requires_grad());
    EXPECT_EQ(tape().size(), 0u);
  }
  Var c(Tensor::full({2}, 1.0f), false);
  Var y = sum(mul(c, c));
  EXPECT_FALSE(y.requires_grad());
  EXPECT_THROW(tape().backward(y), Error);
  Var d(Tensor::full({3}, 1.0f), true);
  EXPECT_THROW(add(a, d), Error);
  Var z = mul(a, a);
  EXPECT_THROW(tape().backward(z), Error) << "non-scalar root needs a seed";
  tape().reset();
}
