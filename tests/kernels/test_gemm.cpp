#include <gtest/gtest.h>

#include <cmath>

#include "kernels/gemm.h"
#include "kernels/linear.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::kernels;

// Sizes swept around Eigen's register/cache blocking edges.
TEST(Gemm, MatchesReferenceAcrossShapesAndTransposes) {
  Rng rng(7);
  const int64_t sizes[] = {1, 3, 7, 16, 17, 63, 64, 65, 129};
  for (int64_t M : sizes)
    for (int64_t N : {int64_t{1}, int64_t{5}, int64_t{16}, int64_t{33}})
      for (int64_t K : {int64_t{1}, int64_t{9}, int64_t{64}, int64_t{257}})
        for (int ta = 0; ta < 2; ++ta)
          for (int tb = 0; tb < 2; ++tb) {
            Tensor A = test::random_tensor({M * K}, rng), B = test::random_tensor({K * N}, rng);
            Tensor C = test::random_tensor({M * N}, rng), R = C.clone();
            GemmDims d{.M = M, .N = N, .K = K, .trans_a = bool(ta), .trans_b = bool(tb), .alpha = 0.5f, .beta = 0.25f};
            gemm(C.data(), A.data(), B.data(), d);
            gemm_reference(R.data(), A.data(), B.data(), d);
            ASSERT_LE(test::max_scaled_error(C, R, 1e-5 * K, 1e-4), 1.0)
                << "M=" << M << " N=" << N << " K=" << K << " ta=" << ta << " tb=" << tb;
          }
}

TEST(Gemm, BetaZeroIgnoresNaNInOutputAndHonoursLeadingDims) {
  Rng rng(3);
  const int64_t M = 5, N = 4, K = 3, ldc = 7;
  Tensor A = test::random_tensor({M * K}, rng), B = test::random_tensor({K * N}, rng);
  Tensor C = Tensor::full({M * ldc}, NAN), R = Tensor::full({M * ldc}, NAN);
  gemm(C.data(), A.data(), B.data(), {.M = M, .N = N, .K = K, .ldc = ldc});
  gemm_reference(R.data(), A.data(), B.data(), {.M = M, .N = N, .K = K, .ldc = ldc});
  for (int64_t i = 0; i < M; ++i)
    for (int64_t j = 0; j < ldc; ++j) {
      if (j < N) {
        EXPECT_TRUE(std::isfinite(C[i * ldc + j]));
        EXPECT_NEAR(C[i * ldc + j], R[i * ldc + j], 1e-5);
      } else {
        EXPECT_TRUE(std::isnan(C[i * ldc + j])) << "wrote outside the leading dimension";
      }
    }
}

TEST(Linear, MatchesReferenceWithAndWithoutBias) {
  Rng rng(11);
  for (int64_t n : {1, 17, 200})
    for (int64_t in : {1, 16, 64})
      for (int64_t out : {1, 11, 64}) {
        Tensor x = test::random_tensor({n, in}, rng), w = test::random_tensor({out, in}, rng),
               b = test::random_tensor({out}, rng);
        Tensor y = Tensor::empty({n, out}), r = Tensor::empty({n, out});
        linear_forward(y.data(), x.data(), w.data(), b.data(), n, in, out);
        linear_forward_reference(r.data(), x.data(), w.data(), b.data(), n, in, out);
        ASSERT_LE(test::max_scaled_error(y, r, 1e-5 * in, 1e-4), 1.0);
        linear_forward(y.data(), x.data(), w.data(), nullptr, n, in, out);
        linear_forward_reference(r.data(), x.data(), w.data(), nullptr, n, in, out);
        ASSERT_LE(test::max_scaled_error(y, r, 1e-5 * in, 1e-4), 1.0);
      }
}
