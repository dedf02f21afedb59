// The arena-backed GEMM: its own 2-thread split against the reference at sizes that cross the
// split and blocking edges, bit-identical results at 1 and 2 threads, and no malloc when warm.
#include <gtest/gtest.h>

#include <omp.h>

#include "kernels/gemm.h"
#include "tests/kernels/thread_counts.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::kernels;

namespace {
struct Case {
  int64_t M, N, K;
};
// Large enough to be split into parts (>= 4 MFLOP), with M or N the larger, odd sizes
// around the register panel (48 rows) and the part length (64), leading dimensions padded.
const Case kCases[] = {{64, 2280, 576}, {2281, 64, 100}, {129, 131, 257}, {48, 4000, 33},
                       {500, 97, 1030}, {1, 20000, 200}, {20000, 10, 64}, {300, 300, 300}};

Tensor run_gemm(const Case& c, bool ta, bool tb, float alpha, float beta, int64_t pad, int threads) {
  Rng rng(static_cast<uint64_t>(c.M * 131 + c.N * 7 + c.K + ta * 2 + tb));
  const int64_t lda = (ta ? c.M : c.K) + pad, ldb = (tb ? c.K : c.N) + pad, ldc = c.N + pad;
  Tensor A = test::random_tensor({(ta ? c.K : c.M) * lda}, rng);
  Tensor B = test::random_tensor({(tb ? c.N : c.K) * ldb}, rng);
  Tensor C = test::random_tensor({c.M * ldc}, rng);
  const GemmDims d{.M = c.M, .N = c.N, .K = c.K, .trans_a = ta, .trans_b = tb, .alpha = alpha, .beta = beta,
                   .lda = lda, .ldb = ldb, .ldc = ldc};
  return test::at_threads(threads, [&] {
    gemm(C.data(), A.data(), B.data(), d);
    return C;
  });
}
Tensor run_reference(const Case& c, bool ta, bool tb, float alpha, float beta, int64_t pad) {
  Rng rng(static_cast<uint64_t>(c.M * 131 + c.N * 7 + c.K + ta * 2 + tb));
  const int64_t lda = (ta ? c.M : c.K) + pad, ldb = (tb ? c.K : c.N) + pad, ldc = c.N + pad;
  Tensor A = test::random_tensor({(ta ? c.K : c.M) * lda}, rng);
  Tensor B = test::random_tensor({(tb ? c.N : c.K) * ldb}, rng);
  Tensor C = test::random_tensor({c.M * ldc}, rng);
  gemm_reference(C.data(), A.data(), B.data(),
                 {.M = c.M, .N = c.N, .K = c.K, .trans_a = ta, .trans_b = tb, .alpha = alpha, .beta = beta,
                  .lda = lda, .ldb = ldb, .ldc = ldc});
  return C;
}
}  // namespace

TEST(GemmOwned, SplitProblemsMatchReferenceAndAreThreadCountInvariant) {
  // Smaller configuration under emulation (the reference is a scalar loop nest): each case runs
  // one of the four transpose / scale / padding variants in turn, so every variant still runs.
  const bool smaller = test::under_emulation();
  int index = 0;
  for (const Case& c : kCases) {
    const int variant = index++ % 4;
    for (int t = 0; t < 4; ++t) {
      if (smaller && t != variant) continue;
      const bool ta = t & 1, tb = t & 2;
      const float alpha = t == 3 ? -0.75f : 1.0f, beta = t == 1 ? 0.5f : (t == 2 ? 1.0f : 0.0f);
      const int64_t pad = t == 2 ? 3 : 0;
      Tensor one = run_gemm(c, ta, tb, alpha, beta, pad, 1);
      Tensor two = run_gemm(c, ta, tb, alpha, beta, pad, 2);
      Tensor ref = run_reference(c, ta, tb, alpha, beta, pad);
      const std::string where = "M=" + std::to_string(c.M) + " N=" + std::to_string(c.N) + " K=" +
                                std::to_string(c.K) + " ta=" + std::to_string(ta) + " tb=" + std::to_string(tb);
      EXPECT_TRUE(test::bitwise_equal(one, two)) << where;
      // Float32 sums of K products in [-1, 1): error grows like sqrt(K) ulps of the row norm.
      EXPECT_LE(test::max_scaled_error(two, ref, 2e-6 * c.K, 1e-4), 1.0) << where;
    }
  }
}

TEST(GemmOwned, InsideAParallelRegionEachCallIsSerialAndTheSame) {
  const Case c{200, 300, 150};
  Tensor expect = run_gemm(c, false, true, 1.0f, 0.0f, 0, 1);
  Tensor got[2];
#pragma omp parallel for num_threads(2)
  for (int i = 0; i < 2; ++i) got[i] = run_gemm(c, false, true, 1.0f, 0.0f, 0, 2);
  EXPECT_TRUE(test::bitwise_equal(got[0], expect));
  EXPECT_TRUE(test::bitwise_equal(got[1], expect));
}

TEST(GemmOwned, WarmCallsMakeNoMalloc) {
  if (!test::malloc_counter_active()) GTEST_SKIP() << "malloc counting is off under AddressSanitizer";
  Rng rng(5);
  // Shapes of the conv bands (serial inside OpenMP) and of a split call (threaded here).
  Tensor A = test::random_tensor({600 * 600}, rng), B = test::random_tensor({600 * 2400}, rng);
  Tensor C = Tensor::empty({600 * 2400});
  auto loop = [&] {
    gemm(C.data(), A.data(), B.data(), {.M = 64, .N = 2280, .K = 576});
    gemm(C.data(), A.data(), B.data(), {.M = 576, .N = 2280, .K = 64, .trans_a = true, .beta = 1.0f});
    gemm(C.data(), A.data(), B.data(), {.M = 64, .N = 576, .K = 2280, .trans_b = true});
    gemm(C.data(), A.data(), B.data(), {.M = 2400, .N = 10, .K = 64});
#pragma omp parallel for num_threads(2)
    for (int i = 0; i < 2; ++i)
      gemm(C.data() + i * 64 * 600, A.data(), B.data(), {.M = 64, .N = 600, .K = 300});
  };
  {  // the counter is live: Eigen's product expression mallocs its packing buffers
    const uint64_t before = test::malloc_calls();
    gemm_eigen_product(C.data(), A.data(), B.data(), {.M = 64, .N = 2280, .K = 576});
    EXPECT_GT(test::malloc_calls() - before, 0u);
  }
  for (int threads : {1, 2}) {
    test::at_threads(threads, [&] {
      loop();
      loop();
      const uint64_t before = test::malloc_calls();
      loop();
      loop();
      EXPECT_EQ(test::malloc_calls() - before, 0u) << "at " << threads << " threads";
      return 0;
    });
  }
}

// The former Eigen product path stays correct (benchmarks compare against it).
TEST(GemmOwned, EigenProductPathMatchesReference) {
  Rng rng(9);
  for (int t = 0; t < 4; ++t) {
    const bool ta = t & 1, tb = t & 2;
    const int64_t M = 70, N = 90, K = 130;
    Tensor A = test::random_tensor({M * K}, rng), B = test::random_tensor({K * N}, rng);
    Tensor C = test::random_tensor({M * N}, rng), R = C.clone();
    const GemmDims d{.M = M, .N = N, .K = K, .trans_a = ta, .trans_b = tb, .alpha = 0.5f, .beta = 0.25f};
    gemm_eigen_product(C.data(), A.data(), B.data(), d);
    gemm_reference(R.data(), A.data(), B.data(), d);
    EXPECT_LE(test::max_scaled_error(C, R, 2e-6 * K, 1e-4), 1.0) << "ta=" << ta << " tb=" << tb;
  }
}
