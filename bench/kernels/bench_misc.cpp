// The dense kernels around the convolutions, at the UNet's sizes (480x302 input, 64 channels
// at full resolution) and a frame's point count (20000 points, 11 classes). Each reports the
// bytes it must move per call (a lower bound: inputs read once, outputs written once) as a
// rate, so the figure compares with the machine's memory bandwidth. Arg: threads.
#include <benchmark/benchmark.h>

#include "kernels/concat.h"
#include "kernels/dropout.h"
#include "kernels/gather.h"
#include "kernels/pool.h"
#include "kernels/resize.h"
#include "kernels/softmax.h"
#include "tensor/random.h"
#include "tensor/tensor.h"
#include "tensor/threads.h"

using namespace comac;
namespace k = comac::kernels;

namespace {
constexpr int64_t kC = 64, kH = 302, kW = 480;  // e0 of the 2D UNet
constexpr int64_t kPoints = 20000, kClasses = 11;

Tensor filled(const Shape& s, uint64_t seed, float lo = -1.0f, float hi = 1.0f) {
  Rng rng(seed);
  Tensor t = Tensor::empty(s);
  for (int64_t i = 0; i < t.numel(); ++i) t[i] = rng.uniform(lo, hi);
  return t;
}
void set_bytes(benchmark::State& state, double bytes) {
  state.counters["bytes/s"] = benchmark::Counter(bytes, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["threads"] = static_cast<double>(state.range(0));
}
void threads_from(benchmark::State& state) { set_num_threads(static_cast<int>(state.range(0))); }
}  // namespace

// Stem max-pool 3x3 / 2 / 1: [1, 64, 302, 480] -> [1, 64, 151, 240] (+ int32 argmax).
// Arg 1: with argmax (training) or without (inference).
static void BM_MaxPoolForward(benchmark::State& state) {
  threads_from(state);
  const bool with_argmax = state.range(1) == 1;
  k::PoolDims d{.N = 1, .C = kC, .H = kH, .W = kW};
  Tensor x = filled({1, kC, kH, kW}, 1), y = Tensor::zeros({1, kC, d.out_h(), d.out_w()});
  IntTensor a = IntTensor::zeros(y.shape());
  for (auto _ : state) {
    k::max_pool2d_forward(y.data(), with_argmax ? a.data() : nullptr, x.data(), d);
    benchmark::DoNotOptimize(y.data());
  }
  set_bytes(state, 4.0 * (x.numel() + (with_argmax ? 2 : 1) * y.numel()));
}
static void BM_MaxPoolBackward(benchmark::State& state) {
  threads_from(state);
  k::PoolDims d{.N = 1, .C = kC, .H = kH, .W = kW};
  Tensor x = filled({1, kC, kH, kW}, 1), y = filled({1, kC, d.out_h(), d.out_w()}, 12), dx = x.clone();
  IntTensor a = IntTensor::zeros(y.shape());
  k::max_pool2d_forward(y.data(), a.data(), x.data(), d);
  for (auto _ : state) {
    k::max_pool2d_backward(dx.data(), y.data(), a.data(), d);
    benchmark::DoNotOptimize(dx.data());
  }
  set_bytes(state, 4.0 * (2 * dx.numel() + 2 * y.numel()));
}

// Upsampling [1, 64, 151, 240] -> [1, 64, 302, 480]; mode 0 nearest, 1 bilinear.
static void BM_Upsample2x(benchmark::State& state) {
  threads_from(state);
  const bool bilinear = state.range(1) == 1, backward = state.range(2) == 1;
  k::ResizeDims d{.planes = kC, .in_h = kH / 2, .in_w = kW / 2, .out_h = kH, .out_w = kW};
  Tensor x = filled({kC, kH / 2, kW / 2}, 2), y = filled({kC, kH, kW}, 13), dx = x.clone();
  for (auto _ : state) {
    if (backward)
      (bilinear ? k::resize_bilinear_backward : k::resize_nearest_backward)(dx.data(), y.data(), d);
    else
      (bilinear ? k::resize_bilinear_forward : k::resize_nearest_forward)(y.data(), x.data(), d);
    benchmark::DoNotOptimize(y.data());
    benchmark::DoNotOptimize(dx.data());
  }
  set_bytes(state, 4.0 * (y.numel() + (backward ? 2 : 1) * x.numel()));
}

// An augmentation view: the image [3, 302, 480] resized by s (x 1000 in the argument).
static void BM_ImageView(benchmark::State& state) {
  threads_from(state);
  const double s = state.range(1) / 1000.0;
  k::ResizeDims d{.planes = 3, .in_h = kH, .in_w = kW, .out_h = k::resized_size(kH, s), .out_w = k::resized_size(kW, s)};
  Tensor x = filled({3, kH, kW}, 3, 0, 1), y = Tensor::zeros({3, d.out_h, d.out_w});
  for (auto _ : state) {
    k::resize_bilinear_forward(y.data(), x.data(), d);
    benchmark::DoNotOptimize(y.data());
  }
  set_bytes(state, 4.0 * (x.numel() + y.numel()));
}

// Softmax over [20000, 11]; and cross-entropy forward + backward (the per-frame loss).
static void BM_Softmax(benchmark::State& state) {
  threads_from(state);
  Tensor z = filled({kPoints, kClasses}, 4, -5, 5), p = Tensor::zeros(z.shape());
  for (auto _ : state) {
    k::softmax_forward(p.data(), z.data(), kPoints, kClasses);
    benchmark::DoNotOptimize(p.data());
  }
  set_bytes(state, 8.0 * z.numel());
}
static void BM_CrossEntropyFwdBwd(benchmark::State& state) {
  threads_from(state);
  Tensor z = filled({kPoints, kClasses}, 5, -5, 5), dz = Tensor::zeros(z.shape()), st = Tensor::zeros({kPoints, 2});
  IntTensor y = IntTensor::empty({kPoints});
  Rng rng(6);
  for (int64_t i = 0; i < kPoints; ++i) y[i] = static_cast<int32_t>(rng.below(kClasses));
  for (auto _ : state) {
    float loss;
    double tw;
    k::cross_entropy_forward(&loss, st.data(), &tw, z.data(), y.data(), nullptr, kPoints, kClasses);
    k::cross_entropy_backward(dz.data(), 1.0f, z.data(), st.data(), y.data(), nullptr, tw, kPoints, kClasses);
    benchmark::DoNotOptimize(dz.data());
  }
  set_bytes(state, 4.0 * (4 * z.numel() + 2 * kPoints));
}

// The 2D features at 20000 point pixels, [1, 64, 302, 480] -> [20000, 64], and its scatter.
static void BM_GatherPixels(benchmark::State& state) {
  threads_from(state);
  const bool backward = state.range(1) == 1;
  Tensor x = filled({kC, kH, kW}, 7), y = filled({kPoints, kC}, 14), dx = x.clone();
  IntTensor pix = IntTensor::empty({kPoints, 2});
  // LiDAR-like order: scan rows of points sweeping across the image.
  for (int64_t m = 0; m < kPoints; ++m) {
    pix[2 * m] = static_cast<int32_t>(120 + (m / 320) * 2 % 180);
    pix[2 * m + 1] = static_cast<int32_t>((m % 320) * kW / 320);
  }
  for (auto _ : state) {
    if (backward)
      k::gather_pixels_backward(dx.data(), y.data(), pix.data(), kPoints, kC, kH, kW);
    else
      k::gather_pixels_forward(y.data(), x.data(), pix.data(), kPoints, kC, kH, kW);
    benchmark::DoNotOptimize(y.data());
    benchmark::DoNotOptimize(dx.data());
  }
  set_bytes(state, 4.0 * (backward ? 3 : 2) * kPoints * kC);
}

// Per-pixel rows for a dense loss: [1, 64, 302, 480] -> [144960, 64].
static void BM_NchwToRows(benchmark::State& state) {
  threads_from(state);
  Tensor x = filled({kC, kH * kW}, 8), y = Tensor::zeros({kH * kW, kC});
  for (auto _ : state) {
    k::nchw_to_rows_forward(y.data(), x.data(), 1, kC, kH * kW);
    benchmark::DoNotOptimize(y.data());
  }
  set_bytes(state, 8.0 * x.numel());
}

// The last decoder skip: [1, 64, 302, 480] + [1, 64, 302, 480] -> [1, 128, 302, 480].
static void BM_Concat(benchmark::State& state) {
  threads_from(state);
  const int64_t n = kC * kH * kW;
  Tensor a = filled({n}, 9), b = filled({n}, 10), y = Tensor::zeros({2 * n});
  for (auto _ : state) {
    k::concat_forward(y.data(), a.data(), b.data(), 1, n, n);
    benchmark::DoNotOptimize(y.data());
  }
  set_bytes(state, 16.0 * n);
}

// Dropout(0.4) on layer3's output [1, 256, 38, 60] (mask drawn, applied).
static void BM_Dropout(benchmark::State& state) {
  threads_from(state);
  const int64_t n = 256 * 38 * 60;
  Tensor x = filled({n}, 11), y = Tensor::zeros({n}), m = Tensor::zeros({n});
  uint64_t seed = 1;
  for (auto _ : state) {
    k::dropout_forward(y.data(), m.data(), x.data(), n, 0.4f, seed++);
    benchmark::DoNotOptimize(y.data());
  }
  set_bytes(state, 12.0 * n);
}

BENCHMARK(BM_MaxPoolForward)->ArgNames({"threads", "argmax"})->ArgsProduct({{1, 2}, {0, 1}})->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MaxPoolBackward)->ArgName("threads")->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Upsample2x)
    ->ArgNames({"threads", "bilinear", "backward"})
    ->ArgsProduct({{1, 2}, {0, 1}, {0, 1}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ImageView)
    ->ArgNames({"threads", "scale_x1000"})
    ->ArgsProduct({{1, 2}, {500, 625, 750, 875}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Softmax)->ArgName("threads")->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CrossEntropyFwdBwd)->ArgName("threads")->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GatherPixels)
    ->ArgNames({"threads", "backward"})
    ->ArgsProduct({{1, 2}, {0, 1}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_NchwToRows)->ArgName("threads")->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Concat)->ArgName("threads")->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Dropout)->ArgName("threads")->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
