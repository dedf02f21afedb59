#include <benchmark/benchmark.h>

#include "kernels/gemm.h"
#include "tensor/random.h"
#include "tensor/tensor.h"
#include "tensor/threads.h"

using namespace comac;

// GEMM C[M,N] = A[M,K] B[K,N]; args: M, N, K, threads. BM_Gemm is kernels::gemm (Eigen's
// serial kernel, arena packing buffers, our own split over threads); BM_GemmEigenProduct the
// former path through Eigen's product expression (its own threading, malloc'd buffers).
template <bool kEigenProduct>
static void BM_GemmImpl(benchmark::State& state) {
  const int64_t M = state.range(0), N = state.range(1), K = state.range(2);
  set_num_threads(static_cast<int>(state.range(3)));
  Rng rng(1);
  Tensor A = Tensor::empty({M, K}), B = Tensor::empty({K, N}), C = Tensor::empty({M, N});
  for (int64_t i = 0; i < A.numel(); ++i) A[i] = rng.uniform(-1, 1);
  for (int64_t i = 0; i < B.numel(); ++i) B[i] = rng.uniform(-1, 1);
  for (auto _ : state) {
    if constexpr (kEigenProduct) kernels::gemm_eigen_product(C.data(), A.data(), B.data(), {.M = M, .N = N, .K = K});
    else kernels::gemm(C.data(), A.data(), B.data(), {.M = M, .N = N, .K = K});
    benchmark::DoNotOptimize(C.data());
  }
  state.counters["FLOP/s"] = benchmark::Counter(2.0 * M * N * K, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["threads"] = static_cast<double>(state.range(3));
}
static void BM_Gemm(benchmark::State& state) { BM_GemmImpl<false>(state); }
static void BM_GemmEigenProduct(benchmark::State& state) { BM_GemmImpl<true>(state); }
static void gemm_args(benchmark::internal::Benchmark* b) {
  b->ArgNames({"M", "N", "K", "threads"})
    ->Args({1024, 1024, 1024, 1})
    ->Args({1024, 1024, 1024, 2})
    ->Args({20000, 16, 16, 1})
    ->Args({20000, 16, 16, 2})
    ->Args({20000, 32, 16, 2})
    ->Args({20000, 16, 432, 1})
    ->Args({20000, 16, 432, 2})
    ->Args({20000, 32, 432, 2})
    ->Args({64, 2280, 576, 1})    // conv 3x3 64->64 band shapes
    ->Args({64, 2280, 576, 2})
    ->Args({576, 2280, 64, 2})
    ->Args({256, 2280, 2304, 2})  // conv 3x3 256->256 at 38x60, whole image
    ->Args({256, 2304, 2280, 2})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
}
BENCHMARK(BM_Gemm)->Apply(gemm_args);
BENCHMARK(BM_GemmEigenProduct)->Apply(gemm_args);
