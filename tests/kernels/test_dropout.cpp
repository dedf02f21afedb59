#include <gtest/gtest.h>

#include <cmath>

#include "kernels/dropout.h"
#include "tensor/tensor.h"
#include "tests/kernels/thread_counts.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::kernels;

TEST(Dropout, FastMatchesReferenceAroundChunkEdges) {
  Rng rng(1);
  for (int64_t n : {int64_t{1}, int64_t{7}, kDropoutChunk - 1, kDropoutChunk, kDropoutChunk + 1, 5 * kDropoutChunk + 3,
                    int64_t{100000}})
    for (float p : {0.0f, 0.1f, 0.4f, 1.0f}) {
      Tensor x = test::random_tensor({n}, rng), y = Tensor::empty({n}), m = y.clone(), yr = y.clone(), mr = y.clone();
      dropout_forward(y.data(), m.data(), x.data(), n, p, 1234);
      dropout_forward_reference(yr.data(), mr.data(), x.data(), n, p, 1234);
      ASSERT_TRUE(test::bitwise_equal(m, mr)) << n << " " << p;
      ASSERT_TRUE(test::bitwise_equal(y, yr)) << n << " " << p;
    }
}

// Inverted dropout: about p of the elements are zero, the others are x / (1 - p).
TEST(Dropout, DropsTheRightFractionAndScalesTheKeptOnes) {
  const int64_t n = 200000;
  const float p = 0.4f;
  Tensor x = Tensor::full({n}, 2.0f), y = Tensor::empty({n}), m = y.clone();
  dropout_forward(y.data(), m.data(), x.data(), n, p, 99);
  int64_t dropped = 0;
  for (int64_t i = 0; i < n; ++i) {
    if (y[i] == 0.0f) {
      ++dropped;
      EXPECT_EQ(m[i], 0.0f);
    } else {
      ASSERT_FLOAT_EQ(y[i], 2.0f / 0.6f);
    }
  }
  const double sd = std::sqrt(n * p * (1 - p));  // binomial
  EXPECT_NEAR(static_cast<double>(dropped), n * p, 5 * sd);
  // Chunks are not copies of one another (each has its own generator).
  int64_t same = 0;
  for (int64_t i = 0; i < kDropoutChunk; ++i) same += (m[i] == m[i + kDropoutChunk]);
  EXPECT_LT(same, kDropoutChunk * 0.7);
}

TEST(Dropout, BackwardUsesTheMaskAndSeedsDiffer) {
  Rng rng(2);
  const int64_t n = 10000;
  Tensor x = test::random_tensor({n}, rng), y = Tensor::empty({n}), m = y.clone(), m2 = y.clone();
  dropout_forward(y.data(), m.data(), x.data(), n, 0.5f, 7);
  dropout_forward(y.data(), m2.data(), x.data(), n, 0.5f, 8);
  EXPECT_FALSE(test::bitwise_equal(m, m2));
  Tensor dy = test::random_tensor({n}, rng), dx = Tensor::full({n}, 1.0f);
  dropout_backward(dx.data(), dy.data(), m.data(), n);
  for (int64_t i = 0; i < n; ++i) ASSERT_FLOAT_EQ(dx[i], 1.0f + dy[i] * m[i]);
}

TEST(Dropout, SameMaskAtOneAndTwoThreadsAndBadProbability) {
  Rng rng(3);
  const int64_t n = 300000;
  Tensor x = test::random_tensor({n}, rng);
  auto run = [&]() {
    Tensor y = Tensor::empty({n}), m = y.clone();
    dropout_forward(y.data(), m.data(), x.data(), n, 0.3f, 42);
    return y;
  };
  EXPECT_TRUE(test::bitwise_equal(test::at_threads(1, run), test::at_threads(2, run)));
  float a[1] = {1}, b[1], c[1];
  EXPECT_THROW(dropout_forward(b, c, a, 1, 1.5f, 1), Error);
  EXPECT_THROW(dropout_forward(b, c, a, 1, NAN, 1), Error);
}
