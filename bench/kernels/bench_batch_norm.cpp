// Batch norm over NCHW at the UNetResNet34 activation shapes (batch 1, 480x302 image), in
// training mode (batch statistics): forward = statistics + apply, backward = the two
// per-channel sums + the input gradient, at 1 and 2 threads. Counter bytes/s counts the
// passes over memory: forward reads x twice and writes y (3 x 4 bytes per element),
// backward reads x and dy twice and reads and writes dx (6 x 4 bytes per element).
#include <benchmark/benchmark.h>

#include <cmath>

#include "kernels/batch_norm.h"
#include "tensor/random.h"
#include "tensor/tensor.h"
#include "tensor/threads.h"

using namespace comac;
using namespace comac::kernels;

namespace {

struct BnSetup {
  BnDims d;
  Tensor x, y, dy, dx, gamma, beta, mean, var, invstd, dgamma, dbeta;
  explicit BnSetup(const benchmark::State& state)
      : d{.outer = 1, .channels = state.range(0), .inner = state.range(1) * state.range(2)} {
    Rng rng(5);
    const int64_t n = d.outer * d.channels * d.inner, C = d.channels;
    x = Tensor::empty({n});
    dy = Tensor::empty({n});
    for (int64_t i = 0; i < n; ++i) {
      x[i] = rng.uniform(-2.0f, 3.0f);
      dy[i] = rng.uniform(-1.0f, 1.0f);
    }
    y = Tensor::zeros({n});
    dx = Tensor::zeros({n});
    gamma = Tensor::full({C}, 1.5f);
    beta = Tensor::full({C}, 0.25f);
    mean = Tensor::zeros({C});
    var = Tensor::zeros({C});
    invstd = Tensor::zeros({C});
    dgamma = Tensor::zeros({C});
    dbeta = Tensor::zeros({C});
  }
  void forward() {
    batch_norm_stats(mean.data(), var.data(), x.data(), d);
    for (int64_t c = 0; c < d.channels; ++c) invstd[c] = 1.0f / std::sqrt(var[c] + 1e-5f);
    batch_norm_apply(y.data(), x.data(), mean.data(), invstd.data(), gamma.data(), beta.data(), d);
  }
  void backward() {
    batch_norm_backward(dx.data(), dgamma.data(), dbeta.data(), dy.data(), x.data(), mean.data(), invstd.data(),
                        gamma.data(), d, true);
  }
  double elements() const { return static_cast<double>(d.outer * d.channels * d.inner); }
};

void counters(benchmark::State& state, double bytes) {
  state.counters["bytes/s"] = benchmark::Counter(bytes, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["threads"] = static_cast<double>(state.range(3));
}

// args: C, H, W, threads (batch 1)
void BM_BatchNormForward(benchmark::State& state) {
  set_num_threads(static_cast<int>(state.range(3)));
  BnSetup s(state);
  for (auto _ : state) {
    s.forward();
    benchmark::DoNotOptimize(s.y.data());
  }
  counters(state, 3 * 4 * s.elements());
}

void BM_BatchNormBackward(benchmark::State& state) {
  set_num_threads(static_cast<int>(state.range(3)));
  BnSetup s(state);
  s.forward();
  for (auto _ : state) {
    s.backward();
    benchmark::DoNotOptimize(s.dx.data());
  }
  counters(state, 6 * 4 * s.elements());
}

void shapes(benchmark::internal::Benchmark* b) {
  b->ArgNames({"C", "H", "W", "threads"});
  for (int t : {1, 2}) {
    b->Args({64, 302, 480, t});  // e0 (conv1 output)
    b->Args({64, 151, 240, t});  // layer1
    b->Args({128, 76, 120, t});  // layer2
    b->Args({256, 38, 60, t});   // layer3
    b->Args({512, 19, 30, t});   // layer4
  }
  b->UseRealTime()->Unit(benchmark::kMillisecond);
}

}  // namespace

BENCHMARK(BM_BatchNormForward)->Apply(shapes);
BENCHMARK(BM_BatchNormBackward)->Apply(shapes);
