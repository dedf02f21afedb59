// What LAME's two affinities cost per frame here (the paper used the linear one, calling
// the k-NN and RBF affinities too expensive for segmentation). On a simulated s2s frame at
// the embedded target camera (240 x 151; the LiDAR points in view do not depend on the image
// size), for one modality with C = 11:
//   BM_LameKnnGraph    the voxel-hash k-NN search (k = 5) over the frame's points; arg: cell (cm)
//   BM_LameKnnFrame    graph + CHOLMOD matrix + the Laplacian iterations to convergence
//   BM_LameLinearFrame F (F^T Y) iterations to convergence, F [N, d] (d = 8: the embedded
//                      UNetSCN's features; 64: the paper's 2D features)
// The probabilities are a softmax of random logits (so the iteration count, reported as a
// counter lame_steps, is typical of an unsure model); the official kNN affinity would form a dense
// N x N distance matrix instead (N^2 * 4 bytes: reported as dense_bytes).
// Args: cell (cm) or feature dim, threads.
#include <benchmark/benchmark.h>

#include <cmath>

#include "comac/data/stream.h"
#include "comac/methods/lame/affinity.h"
#include "comac/methods/lame/knn_graph.h"
#include "comac/methods/lame/laplacian.h"
#include "kernels/normalize.h"
#include "tensor/random.h"
#include "tensor/threads.h"

using namespace comac;
using namespace comac::methods;

namespace {
const data::Frame& frame() {
  static data::Frame f;
  if (!f.points.defined()) {
    data::StreamOptions o;
    o.width = 240;
    o.height = 151;
    o.frames = 1;
    o.classes = "s2s";
    data::Stream s(data::builtin_stream("s2s", "train"), o);
    s.next(f);
  }
  return f;
}

Tensor random_probs(int64_t n, int64_t C) {
  Rng rng(7);
  Tensor p = Tensor::empty({n, C});
  for (int64_t i = 0; i < n; ++i) {
    double s = 0;
    for (int64_t c = 0; c < C; ++c) s += (p[i * C + c] = std::exp(rng.uniform(-2.0f, 2.0f)));
    for (int64_t c = 0; c < C; ++c) p[i * C + c] = static_cast<float>(p[i * C + c] / s);
  }
  return p;
}

void label(benchmark::State& state, const data::Frame& f) {
  set_num_threads(static_cast<int>(state.range(1)));
  state.SetLabel(f.sequence + " frame 0");
  state.counters["points"] = static_cast<double>(f.num_points());
  state.counters["dense_bytes"] = 4.0 * f.num_points() * f.num_points();
}
}  // namespace

static void BM_LameKnnGraph(benchmark::State& state) {
  const data::Frame& f = frame();
  label(state, f);
  KnnSearch search;
  KnnGraph g;
  const double cell = state.range(0) / 100.0;
  for (auto _ : state) {
    search.build(g, f.points, 5, cell);
    benchmark::DoNotOptimize(g.neighbours.data());
  }
  state.counters["cells"] = static_cast<double>(search.last_cells());
  state.counters["points/s"] = benchmark::Counter(static_cast<double>(f.num_points()), benchmark::Counter::kIsIterationInvariantRate);
}

static void BM_LameKnnFrame(benchmark::State& state) {
  const data::Frame& f = frame();
  label(state, f);
  const int64_t n = f.num_points(), C = 11;
  Tensor probs = random_probs(n, C), y;
  KnnSearch search;
  KnnGraph g;
  KnnAffinity w;
  LameScratch scratch;
  int steps = 0;
  for (auto _ : state) {
    search.build(g, f.points, 5, state.range(0) / 100.0);
    w.reset(g, false);
    steps = lame_solve(y, probs, w, {}, scratch);
    benchmark::DoNotOptimize(y.data());
  }
  state.counters["lame_steps"] = steps;
  // One sparse product: 2 flops per stored entry and class.
  state.counters["spmm_FLOP/s"] =
      benchmark::Counter(2.0 * n * 5 * C * steps, benchmark::Counter::kIsIterationInvariantRate);
}

static void BM_LameLinearFrame(benchmark::State& state) {
  const data::Frame& f = frame();
  label(state, f);
  const int64_t n = f.num_points(), C = 11, d = state.range(0);
  Rng rng(8);
  Tensor z = Tensor::empty({n, d}), fn = Tensor::empty({n, d}), norms = Tensor::empty({n});
  for (int64_t i = 0; i < z.numel(); ++i) z[i] = rng.uniform(-1, 1);
  kernels::l2_normalize_forward(fn.data(), norms.data(), z.data(), n, d);
  Tensor probs = random_probs(n, C), y;
  LinearAffinity w;
  LameScratch scratch;
  int steps = 0;
  for (auto _ : state) {
    w.reset(fn);
    steps = lame_solve(y, probs, w, {}, scratch);
    benchmark::DoNotOptimize(y.data());
  }
  state.counters["lame_steps"] = steps;
  state.counters["gemm_FLOP/s"] =
      benchmark::Counter(4.0 * n * d * C * steps, benchmark::Counter::kIsIterationInvariantRate);
}

BENCHMARK(BM_LameKnnGraph)->ArgsProduct({{25, 50, 100}, {1, 2}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LameKnnFrame)->ArgsProduct({{50}, {1, 2}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LameLinearFrame)->ArgsProduct({{8, 64}, {1, 2}})->Unit(benchmark::kMillisecond);
