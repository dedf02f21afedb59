// CoMAC's batched kernels at the paper's sizes: N = 20k points, F = 64 (2D) and 16 (3D),
// K = 11 classes, Nq = 4096 queue entries, N_enq = 200.
#include <benchmark/benchmark.h>

#include "kernels/comac/centroid_weight.h"
#include "kernels/comac/class_queues.h"
#include "kernels/comac/confident_select.h"
#include "kernels/comac/contrastive.h"
#include "kernels/normalize.h"
#include "tensor/random.h"
#include "tensor/threads.h"

using namespace comac;
using namespace comac::kernels;

namespace {
constexpr int64_t K = 11, Nq = 4096, Nenq = 200;
Tensor unit_rows(int64_t n, int64_t f, uint64_t seed) {
  Rng rng(seed);
  Tensor x = Tensor::empty({n, f}), y = Tensor::empty({n, f}), nr = Tensor::empty({n});
  for (int64_t i = 0; i < x.numel(); ++i) x[i] = rng.normal();
  l2_normalize_forward(y.data(), nr.data(), x.data(), n, f);
  return y;
}
}  // namespace

// args: N, F, threads
static void BM_CentroidWeight(benchmark::State& st) {
  const int64_t n = st.range(0), f = st.range(1);
  set_num_threads(static_cast<int>(st.range(2)));
  Tensor z = unit_rows(n, f, 1), mu = unit_rows(K, f, 2), w = Tensor::empty({n});
  IntTensor cls = IntTensor::empty({n});
  Rng rng(3);
  for (int64_t i = 0; i < n; ++i) cls[i] = static_cast<int32_t>(rng.below(K));
  for (auto _ : st) {
    centroid_weight_forward(w.data(), z.data(), mu.data(), cls.data(), n, f, K);
    benchmark::DoNotOptimize(w.data());
  }
  st.counters["FLOP/s"] = benchmark::Counter(2.0 * n * f * K, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_CentroidWeight)->ArgNames({"N", "F", "threads"})->Args({20000, 64, 1})->Args({20000, 64, 2})
    ->Args({20000, 16, 2})->UseRealTime()->Unit(benchmark::kMicrosecond);

// args: N, threads
static void BM_ConfidentSelect(benchmark::State& st) {
  const int64_t n = st.range(0);
  set_num_threads(static_cast<int>(st.range(1)));
  Rng rng(4);
  Tensor p = Tensor::empty({n, K});
  for (int64_t i = 0; i < n; ++i) {
    double s = 0;
    for (int64_t c = 0; c < K; ++c) s += (p[i * K + c] = std::exp(4 * rng.normal()));
    for (int64_t c = 0; c < K; ++c) p[i * K + c] /= static_cast<float>(s);
  }
  IntTensor idx = IntTensor::empty({K, Nenq}), cnt = IntTensor::empty({K});
  for (auto _ : st) {
    confident_select(idx.data(), cnt.data(), p.data(), n, K, {.tau = 0.8f, .n_enq = Nenq});
    benchmark::DoNotOptimize(idx.data());
  }
  st.counters["points/s"] = benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_ConfidentSelect)->ArgNames({"N", "threads"})->Args({20000, 1})->UseRealTime()->Unit(benchmark::kMicrosecond);

// One frame of queue traffic: N_enq rows into every class queue, then the centroids. args: F
static void BM_QueueEnqueueAndCentroids(benchmark::State& st) {
  const int64_t f = st.range(0);
  ClassQueues q(K, Nq, f);
  q.init_from(unit_rows(K * Nq, f, 5).reshape({K, Nq, f}));
  Tensor rows = unit_rows(Nenq, f, 6), c = Tensor::empty({K, f});
  for (auto _ : st) {
    for (int64_t k = 0; k < K; ++k) q.enqueue(k, rows.data(), Nenq);
    q.centroids(c.data());
    benchmark::DoNotOptimize(c.data());
  }
  st.counters["bytes/s"] =
      benchmark::Counter(2.0 * K * Nenq * f * sizeof(float), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_QueueEnqueueAndCentroids)->Arg(64)->Arg(16)->Unit(benchmark::kMicrosecond);

// Loss + gradient of eq. 14 against all K * Nq queue entries. args: anchors M, F, threads
static void BM_Contrastive(benchmark::State& st) {
  const int64_t m = st.range(0), f = st.range(1);
  set_num_threads(static_cast<int>(st.range(2)));
  Tensor a = unit_rows(m, f, 7), q = unit_rows(K * Nq, f, 8), da = Tensor::zeros({m, f});
  IntTensor cls = IntTensor::empty({m});
  for (int64_t i = 0; i < m; ++i) cls[i] = static_cast<int32_t>(i % K);
  for (auto _ : st) {
    double l = class_contrastive_forward_backward(da.data(), 1.0f, a.data(), cls.data(), q.data(), m, f, K, Nq, {});
    benchmark::DoNotOptimize(l);
  }
  st.counters["FLOP/s"] =
      benchmark::Counter(4.0 * m * K * Nq * f, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_Contrastive)->ArgNames({"M", "F", "threads"})->Args({2200, 64, 1})->Args({2200, 64, 2})
    ->Args({2200, 16, 2})->Args({500, 64, 2})->UseRealTime()->Unit(benchmark::kMillisecond);
