// Fused BN + ReLU (kernels/bn_relu.h) at the UNetResNet34 activation shapes, training mode
// (batch statistics), beside the unfused batch_norm + relu kernels (bench_batch_norm has the
// batch-norm kernels alone). Counter bytes/s counts one read of each input and one write of
// each output (forward: x, y; backward: dy, y, x, dx read and written), so the rates compare
// time for the same work.
#include <benchmark/benchmark.h>

#include <cmath>

#include "kernels/batch_norm.h"
#include "kernels/bn_relu.h"
#include "tensor/random.h"
#include "tensor/tensor.h"
#include "tensor/threads.h"

using namespace comac;
using namespace comac::kernels;

namespace {

struct Setup {
  BnDims d;
  Tensor x, y, z, dy, dx, dz, gamma, beta, mean, var, invstd, dgamma, dbeta;
  explicit Setup(const benchmark::State& state)
      : d{.outer = 1, .channels = state.range(0), .inner = state.range(1) * state.range(2)} {
    Rng rng(5);
    const int64_t n = d.channels * d.inner, C = d.channels;
    x = Tensor::empty({n});
    dy = Tensor::empty({n});
    for (int64_t i = 0; i < n; ++i) x[i] = rng.uniform(-2.0f, 3.0f), dy[i] = rng.uniform(-1.0f, 1.0f);
    y = Tensor::zeros({n}), z = Tensor::zeros({n}), dx = Tensor::zeros({n}), dz = Tensor::zeros({n});
    gamma = Tensor::full({C}, 1.5f), beta = Tensor::full({C}, 0.25f);
    mean = Tensor::zeros({C}), var = Tensor::zeros({C}), invstd = Tensor::zeros({C});
    dgamma = Tensor::zeros({C}), dbeta = Tensor::zeros({C});
  }
  double n() const { return static_cast<double>(d.channels * d.inner); }
};

void counters(benchmark::State& state, double bytes) {
  state.counters["bytes/s"] = benchmark::Counter(bytes, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["threads"] = static_cast<double>(state.range(3));
}

// args: C, H, W, threads (batch 1)
void BM_BnReluForward(benchmark::State& state) {
  set_num_threads(static_cast<int>(state.range(3)));
  Setup s(state);
  for (auto _ : state) {
    bn_relu_forward_batch(s.y.data(), s.mean.data(), s.var.data(), s.invstd.data(), s.x.data(), nullptr,
                          s.gamma.data(), s.beta.data(), 1e-5f, s.d);
    benchmark::DoNotOptimize(s.y.data());
  }
  counters(state, 8 * s.n());
}
void BM_BnReluBackward(benchmark::State& state) {
  set_num_threads(static_cast<int>(state.range(3)));
  Setup s(state);
  bn_relu_forward_batch(s.y.data(), s.mean.data(), s.var.data(), s.invstd.data(), s.x.data(), nullptr, s.gamma.data(),
                        s.beta.data(), 1e-5f, s.d);
  for (auto _ : state) {
    bn_relu_backward(s.dx.data(), nullptr, s.dgamma.data(), s.dbeta.data(), s.dy.data(), s.y.data(), s.x.data(),
                     s.mean.data(), s.invstd.data(), s.gamma.data(), s.d, true);
    benchmark::DoNotOptimize(s.dx.data());
  }
  counters(state, 20 * s.n());
}
// The unfused pair: batch_norm (stats + apply) then relu; backward relu then batch_norm.
void BM_BnThenReluForward(benchmark::State& state) {
  set_num_threads(static_cast<int>(state.range(3)));
  Setup s(state);
  for (auto _ : state) {
    batch_norm_stats(s.mean.data(), s.var.data(), s.x.data(), s.d);
    for (int64_t c = 0; c < s.d.channels; ++c) s.invstd[c] = 1.0f / std::sqrt(s.var[c] + 1e-5f);
    batch_norm_apply(s.z.data(), s.x.data(), s.mean.data(), s.invstd.data(), s.gamma.data(), s.beta.data(), s.d);
    relu_forward(s.y.data(), s.z.data(), s.y.numel());
    benchmark::DoNotOptimize(s.y.data());
  }
  counters(state, 8 * s.n());
}
void BM_BnThenReluBackward(benchmark::State& state) {
  set_num_threads(static_cast<int>(state.range(3)));
  Setup s(state);
  bn_relu_forward_batch(s.y.data(), s.mean.data(), s.var.data(), s.invstd.data(), s.x.data(), nullptr, s.gamma.data(),
                        s.beta.data(), 1e-5f, s.d);
  for (auto _ : state) {
    s.dz.zero();
    relu_backward(s.dz.data(), s.dy.data(), s.y.data(), s.y.numel());
    batch_norm_backward(s.dx.data(), s.dgamma.data(), s.dbeta.data(), s.dz.data(), s.x.data(), s.mean.data(),
                        s.invstd.data(), s.gamma.data(), s.d, true);
    benchmark::DoNotOptimize(s.dx.data());
  }
  counters(state, 20 * s.n());
}

void shapes(benchmark::internal::Benchmark* b) {
  b->ArgNames({"C", "H", "W", "threads"});
  for (int t : {1, 2}) {
    b->Args({64, 304, 480, t});  // e0 (conv1 output), decoder level 0
    b->Args({64, 152, 240, t});  // layer1
    b->Args({128, 76, 120, t});  // layer2
    b->Args({256, 38, 60, t});   // layer3
    b->Args({512, 19, 30, t});   // layer4
  }
  b->UseRealTime()->Unit(benchmark::kMillisecond);
}

}  // namespace

BENCHMARK(BM_BnReluForward)->Apply(shapes);
BENCHMARK(BM_BnReluBackward)->Apply(shapes);
BENCHMARK(BM_BnThenReluForward)->Apply(shapes);
BENCHMARK(BM_BnThenReluBackward)->Apply(shapes);
