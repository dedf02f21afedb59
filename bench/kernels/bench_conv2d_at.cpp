// The 2D net's last conv evaluated at M LiDAR-point pixels only: net 0 UNetResNet34's (concat
// of two 64-channel maps -> 64, 3x3, on the padded 304x480 map, BN + ReLU folded into the
// second input), net 1 the embedded preset's narrow net's (16 + 16 -> 16 on 160x240)
// (kernels/conv2d.h, a pixel list) against the same conv over the whole map (Auto: Winograd), per
// pass: forward, input gradient, weight gradient; at 1 and 2 threads. Pixels uniformly random
// (the worst case for locality; real frames come in scan order).
// Names: BM_Conv2dAt<Pass>/net:<n>/points:<M>/threads:<t>; points:0 is the full-map conv.
#include <benchmark/benchmark.h>

#include "kernels/conv2d.h"
#include "tensor/random.h"
#include "tensor/tensor.h"
#include "tensor/threads.h"

using namespace comac;
using namespace comac::kernels;

namespace {

struct NetShape {
  int64_t C, H, W;  // channels of each input part (and out), map size
};
constexpr NetShape kNets[] = {{64, 304, 480}, {16, 160, 240}};

struct Setup {
  int64_t kC, kH, kW;
  Conv2dShape s;
  Tensor xa, xb, w, b, sc, sh, y, dy, dxa, dxb, dw, db;
  IntTensor px;
  int64_t M;
  Setup(const NetShape& net, int64_t points)
      : kC(net.C), kH(net.H), kW(net.W),
        s{.N = 1, .Ci = 2 * kC, .H = kH, .W = kW, .Co = kC, .Kh = 3, .Kw = 3, .pad_h = 1, .pad_w = 1},
        M(points) {
    Rng rng(3);
    auto filled = [&](const Shape& sh, float lo, float hi) {
      Tensor t = Tensor::empty(sh);
      for (int64_t i = 0; i < t.numel(); ++i) t[i] = rng.uniform(lo, hi);
      return t;
    };
    xa = filled({kC, kH, kW}, -1, 1), xb = filled({kC, kH, kW}, -1, 1);
    w = filled({kC, 2 * kC, 3, 3}, -0.1f, 0.1f), b = filled({kC}, -1, 1);
    sc = filled({kC}, 0.5f, 2), sh = filled({kC}, -0.5f, 0.5f);
    const int64_t rows = M > 0 ? M : kH * kW;
    y = Tensor::empty({rows, kC}), dy = filled({rows, kC}, -1, 1);
    dxa = Tensor::zeros({kC, kH, kW}), dxb = Tensor::zeros({kC, kH, kW});
    dw = Tensor::zeros(w.shape()), db = Tensor::zeros({kC});
    px = IntTensor::empty({std::max<int64_t>(M, 1), 2});
    for (int64_t m = 0; m < M; ++m) {
      px[2 * m] = static_cast<int32_t>(rng.below(kH));
      px[2 * m + 1] = static_cast<int32_t>(rng.below(kW));
    }
  }
  // [xa; relu(bn(xb))], over the whole map (M = 0) or at the pixels.
  ConvInput input() const {
    ConvInput in{.x = xb.data(), .head = xa.data(), .head_channels = kC, .preop = BnReluPreop{sc.data(), sh.data()}};
    if (M > 0) in.pixels = ConvPixels{px.data(), M};
    return in;
  }
};

void run(benchmark::State& state, int pass) {
  set_num_threads(static_cast<int>(state.range(2)));
  Setup u(kNets[state.range(0)], state.range(1));
  const Conv2dShape& s = u.s;
  const ConvInput in = u.input();
  for (auto _ : state) {
    if (pass == 0) conv2d_forward(u.y.data(), in, u.w.data(), u.b.data(), s);
    if (pass == 1) conv2d_backward_input({.x = u.dxb.data(), .head = u.dxa.data()}, u.dy.data(), u.w.data(), in, s);
    if (pass == 2) conv2d_backward_weight(u.dw.data(), u.db.data(), u.dy.data(), in, s);
    benchmark::ClobberMemory();
  }
  const double px = u.M > 0 ? static_cast<double>(u.M) : static_cast<double>(u.kH * u.kW);
  state.counters["GFLOP"] = 2.0 * px * s.Co * s.Ci * 9 * 1e-9;
  state.counters["threads"] = static_cast<double>(state.range(2));
}

void args(benchmark::internal::Benchmark* b) {
  b->ArgNames({"net", "points", "threads"})->ArgsProduct({{0, 1}, {0, 8000, 20000}, {1, 2}})->UseRealTime()->Unit(
      benchmark::kMillisecond);
}

}  // namespace

static void BM_Conv2dAtForward(benchmark::State& state) { run(state, 0); }
static void BM_Conv2dAtInputGrad(benchmark::State& state) { run(state, 1); }
static void BM_Conv2dAtWeightGrad(benchmark::State& state) { run(state, 2); }
BENCHMARK(BM_Conv2dAtForward)->Apply(args);
BENCHMARK(BM_Conv2dAtInputGrad)->Apply(args);
BENCHMARK(BM_Conv2dAtWeightGrad)->Apply(args);
