#include <benchmark/benchmark.h>

#include "kernels/gemm.h"
#include "tensor/random.h"
#include "tensor/tensor.h"
#include "tensor/threads.h"

using namespace comac;

// GEMM C[M,N] = A[M,K] B[K,N]; args: M, N, K, threads.
static void BM_Gemm(benchmark::State& state) {
  const int64_t M = state.range(0), N = state.range(1), K = state.range(2);
  set_num_threads(static_cast<int>(state.range(3)));
  Rng rng(1);
  Tensor A = Tensor::empty({M, K}), B = Tensor::empty({K, N}), C = Tensor::empty({M, N});
  for (int64_t i = 0; i < A.numel(); ++i) A[i] = rng.uniform(-1, 1);
  for (int64_t i = 0; i < B.numel(); ++i) B[i] = rng.uniform(-1, 1);
  for (auto _ : state) {
    kernels::gemm(C.data(), A.data(), B.data(), {.M = M, .N = N, .K = K});
    benchmark::DoNotOptimize(C.data());
  }
  state.counters["FLOP/s"] = benchmark::Counter(2.0 * M * N * K, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["threads"] = static_cast<double>(state.range(3));
}
BENCHMARK(BM_Gemm)
    ->ArgNames({"M", "N", "K", "threads"})
    ->Args({1024, 1024, 1024, 1})
    ->Args({1024, 1024, 1024, 2})
    ->Args({20000, 16, 16, 1})
    ->Args({20000, 16, 16, 2})
    ->Args({20000, 32, 16, 2})
    ->Args({20000, 16, 432, 1})
    ->Args({20000, 16, 432, 2})
    ->Args({20000, 32, 432, 2})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
