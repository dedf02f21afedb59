// Sparse engine benchmarks on the bench-scan frame (0) and the KITTI frame (1): kernel maps,
// one submanifold conv, the stride-2 down and transposed up convs. Args: frame, channels,
// threads. Counters: FLOP/s (2 * pairs * Cin * Cout per pass; forward + backward = 3 passes),
// neighbours per voxel (rulebook pairs / voxels, the centre included, as SparseConvNet counts).
#include <benchmark/benchmark.h>

#include "bench/common/bench_frames.h"
#include "sparse_conv/conv.h"
#include "sparse_conv/map_cache.h"
#include "tensor/threads.h"

using namespace comac;
using namespace comac::sparse;
using comac::bench::BenchFrame;

namespace {

const BenchFrame& setup(benchmark::State& state, int threads_arg) {
  const BenchFrame& f = bench::bench_frame(state.range(0));
  set_num_threads(static_cast<int>(state.range(threads_arg)));
  state.SetLabel(f.name);
  return f;
}

void frame_counters(benchmark::State& state, MapCache& maps) {
  const SubmMap& m = maps.subm(0);
  state.counters["voxels"] = static_cast<double>(m.num_sites);
  state.counters["nbr_per_voxel"] = static_cast<double>(m.rulebook_pairs()) / std::max<int64_t>(m.num_sites, 1);
}

Tensor random(Shape s, uint64_t seed) {
  Rng rng(seed);
  Tensor t = Tensor::empty(s);
  for (int64_t i = 0; i < t.numel(); ++i) t[i] = rng.uniform(-1, 1);
  return t;
}

}  // namespace

// Submanifold kernel map from the sorted voxels by the sorted walk (what MapCache builds: no
// table), against the hash reading below.
static void BM_SubmKernelMapWalk(benchmark::State& state) {
  const BenchFrame& f = setup(state, 1);
  SubmMap m;
  for (auto _ : state) {
    build_subm_map(m, f.keys.data(), f.keys.numel());
    benchmark::DoNotOptimize(m.pairs.data());
  }
  state.counters["voxels"] = static_cast<double>(m.num_sites);
  state.counters["pairs"] = static_cast<double>(m.rulebook_pairs());
}
BENCHMARK(BM_SubmKernelMapWalk)->ArgNames({"frame", "threads"})->ArgsProduct({{0, 1}, {1, 2}})->UseRealTime()->Unit(benchmark::kMillisecond);

// Submanifold kernel map from the sorted voxels: the hash table fill plus the 13 half queries.
static void BM_SubmKernelMap(benchmark::State& state) {
  const BenchFrame& f = setup(state, 1);
  CoordHashTable table;
  SubmMap m;
  for (auto _ : state) {
    fill_table(table, f.keys.data(), f.keys.numel());
    build_subm_map(m, f.keys.data(), f.keys.numel(), table);
    benchmark::DoNotOptimize(m.pairs.data());
  }
  state.counters["voxels"] = static_cast<double>(m.num_sites);
  state.counters["nbr_per_voxel"] = static_cast<double>(m.rulebook_pairs()) / m.num_sites;
  state.counters["pairs"] = static_cast<double>(m.rulebook_pairs());
}
BENCHMARK(BM_SubmKernelMap)->ArgNames({"frame", "threads"})->ArgsProduct({{0, 1}, {1, 2}})->UseRealTime()->Unit(benchmark::kMillisecond);

// Every map of a 7-level UNet frame: down-samplings and the submanifold maps of all levels.
static void BM_AllMapsSevenLevels(benchmark::State& state) {
  const BenchFrame& f = setup(state, 1);
  MapCache maps;
  int64_t pairs = 0;
  for (auto _ : state) {
    maps.reset(f.keys);
    pairs = 0;
    for (int l = 0; l < 7; ++l) pairs += maps.subm(l).rulebook_pairs() + (l < 6 ? maps.down(l).num_in : 0);
  }
  state.counters["pairs"] = static_cast<double>(pairs);
  frame_counters(state, maps);
}
BENCHMARK(BM_AllMapsSevenLevels)->ArgNames({"frame", "threads"})->ArgsProduct({{0, 1}, {1, 2}})->UseRealTime()->Unit(benchmark::kMillisecond);

// One submanifold conv C -> C, forward. Args: frame, C, threads, tile (0 = the default).
static void BM_SubmConvForward(benchmark::State& state) {
  const BenchFrame& f = setup(state, 2);
  const int64_t C = state.range(1);
  MapCache maps;
  maps.reset(f.keys);
  const RuleView v = subm_view(maps.subm(0));
  Tensor x = random({v.n_in, C}, 1), w = random({27, C, C}, 2), y = Tensor::empty({v.n_out, C});
  const ConvTuning t{state.range(3)};
  for (auto _ : state) {
    sparse_conv_forward(y.data(), x.data(), w.data(), v, {C, C, 27}, t);
    benchmark::DoNotOptimize(y.data());
  }
  state.counters["FLOP/s"] = benchmark::Counter(2.0 * v.pairs() * C * C, benchmark::Counter::kIsIterationInvariantRate);
  frame_counters(state, maps);
}
BENCHMARK(BM_SubmConvForward)
    ->ArgNames({"frame", "C", "threads", "tile"})
    ->ArgsProduct({{0, 1}, {16, 64}, {1, 2}, {0}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
// The tile sweep that picks conv_tile_rows (bench-scan, 2 threads).
BENCHMARK(BM_SubmConvForward)
    ->Name("BM_SubmConvForwardTileSweep")
    ->ArgNames({"frame", "C", "threads", "tile"})
    ->ArgsProduct({{0}, {16, 64}, {1, 2}, {128, 256, 512, 1024, 2048, 4096, 10040, 20079}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// Forward, input gradient and weight gradient of one submanifold conv C -> C.
static void BM_SubmConvForwardBackward(benchmark::State& state) {
  const BenchFrame& f = setup(state, 2);
  const int64_t C = state.range(1);
  MapCache maps;
  maps.reset(f.keys);
  const RuleView v = subm_view(maps.subm(0));
  Tensor x = random({v.n_in, C}, 1), w = random({27, C, C}, 2), y = Tensor::empty({v.n_out, C}),
         dy = random({v.n_out, C}, 3), dx = Tensor::zeros({v.n_in, C}), dw = Tensor::zeros({27, C, C});
  const ConvDims d{C, C, 27};
  for (auto _ : state) {
    sparse_conv_forward(y.data(), x.data(), w.data(), v, d);
    sparse_conv_backward_input(dx.data(), dy.data(), w.data(), v, d);
    sparse_conv_backward_weight(dw.data(), x.data(), dy.data(), v, d);
    benchmark::DoNotOptimize(dw.data());
  }
  state.counters["FLOP/s"] = benchmark::Counter(6.0 * v.pairs() * C * C, benchmark::Counter::kIsIterationInvariantRate);
  frame_counters(state, maps);
}
BENCHMARK(BM_SubmConvForwardBackward)
    ->ArgNames({"frame", "C", "threads"})
    ->ArgsProduct({{0, 1}, {16, 64}, {1, 2}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// Level 0 -> 1 down conv (C -> 2C) and level 1 -> 0 up conv (2C -> C). Args: frame, C,
// threads, backward (0: forward only, 1: forward + both gradients).
static void strided(benchmark::State& state, bool up) {
  const BenchFrame& f = setup(state, 2);
  const int64_t C = state.range(1), cin = up ? 2 * C : C, cout = up ? C : 2 * C;
  const bool backward = state.range(3) != 0;
  MapCache maps;
  maps.reset(f.keys);
  const RuleView v = up ? up_view(maps.down(0)) : down_view(maps.down(0));
  Tensor x = random({v.n_in, cin}, 1), w = random({8, cin, cout}, 2), y = Tensor::empty({v.n_out, cout}),
         dy = random({v.n_out, cout}, 3), dx = Tensor::zeros({v.n_in, cin}), dw = Tensor::zeros({8, cin, cout});
  const ConvDims d{cin, cout, 8};
  for (auto _ : state) {
    sparse_conv_forward(y.data(), x.data(), w.data(), v, d);
    if (backward) {
      sparse_conv_backward_input(dx.data(), dy.data(), w.data(), v, d);
      sparse_conv_backward_weight(dw.data(), x.data(), dy.data(), v, d);
    }
    benchmark::DoNotOptimize(y.data());
  }
  state.counters["FLOP/s"] = benchmark::Counter((backward ? 6.0 : 2.0) * v.pairs() * cin * cout,
                                                benchmark::Counter::kIsIterationInvariantRate);
  state.counters["coarse_sites"] = static_cast<double>(maps.num_sites(1));
  frame_counters(state, maps);
}
static void BM_DownConv(benchmark::State& state) { strided(state, false); }
static void BM_UpConv(benchmark::State& state) { strided(state, true); }
BENCHMARK(BM_DownConv)
    ->ArgNames({"frame", "C", "threads", "backward"})
    ->ArgsProduct({{0, 1}, {16}, {1, 2}, {0, 1}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_UpConv)
    ->ArgNames({"frame", "C", "threads", "backward"})
    ->ArgsProduct({{0, 1}, {16}, {1, 2}, {0, 1}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// The submanifold convs of each UNetSCN level (m = 16: planes a = 16 (l + 1)), a -> a and the
// post-join 2a -> a, forward + both gradients, over output tiles: the data behind
// conv_tile_rows. Args: frame, level, wide (0: a -> a, 1: 2a -> a), tile (0 = default), threads.
static void BM_LevelSubmConv(benchmark::State& state) {
  const BenchFrame& f = setup(state, 4);
  const int level = static_cast<int>(state.range(1));
  const int64_t a = 16 * (level + 1), cin = state.range(2) ? 2 * a : a;
  MapCache maps;
  maps.reset(f.keys);
  const RuleView v = subm_view(maps.subm(level));
  Tensor x = random({v.n_in, cin}, 1), w = random({27, cin, a}, 2), y = Tensor::empty({v.n_out, a}),
         dy = random({v.n_out, a}, 3), dx = Tensor::zeros({v.n_in, cin}), dw = Tensor::zeros({27, cin, a});
  const ConvDims d{cin, a, 27};
  const ConvTuning t{state.range(3)};
  for (auto _ : state) {
    sparse_conv_forward(y.data(), x.data(), w.data(), v, d, t);
    sparse_conv_backward_input(dx.data(), dy.data(), w.data(), v, d, t);
    sparse_conv_backward_weight(dw.data(), x.data(), dy.data(), v, d);
    benchmark::DoNotOptimize(dw.data());
  }
  state.counters["FLOP/s"] = benchmark::Counter(6.0 * v.pairs() * cin * a, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["sites"] = static_cast<double>(v.n_out);
  state.counters["tile_default"] = static_cast<double>(conv_tile_rows(v.n_out));
}
BENCHMARK(BM_LevelSubmConv)
    ->ArgNames({"frame", "level", "wide", "tile", "threads"})
    ->ArgsProduct({{0}, {0, 1, 2, 3, 4, 5}, {0, 1}, {0, 64, 128, 256, 512, 1024, 2048, 4096}, {1, 2}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// The embedded UNetSCN's submanifold convs (m = 8: planes a = 8 (l + 1), levels 0..4; a -> a
// and the post-join 2a -> a) on the KITTI frame: the forward and the input gradient, each with
// pair_fma (direct 1) and with the gather-GEMM-scatter (direct 0). The data behind
// ConvTuning::direct. Args: level, wide, pass (0 forward, 1 input gradient), direct, threads.
static void BM_SubmConvWidths(benchmark::State& state) {
  const BenchFrame& f = bench::bench_frame(1);
  set_num_threads(static_cast<int>(state.range(4)));
  state.SetLabel(f.name);
  const int level = static_cast<int>(state.range(0));
  const int64_t a = 8 * (level + 1), cin = state.range(1) ? 2 * a : a;
  MapCache maps;
  maps.reset(f.keys);
  const RuleView v = subm_view(maps.subm(level));
  Tensor x = random({v.n_in, cin}, 1), w = random({27, cin, a}, 2), y = Tensor::empty({v.n_out, a}),
         dy = random({v.n_out, a}, 3), dx = Tensor::zeros({v.n_in, cin});
  const ConvDims d{cin, a, 27};
  const ConvTuning t{.direct = state.range(3) != 0};
  const bool input_grad = state.range(2) != 0;
  for (auto _ : state) {
    if (input_grad) sparse_conv_backward_input(dx.data(), dy.data(), w.data(), v, d, t);
    else sparse_conv_forward(y.data(), x.data(), w.data(), v, d, t);
    benchmark::DoNotOptimize(input_grad ? dx.data() : y.data());
  }
  state.counters["FLOP/s"] = benchmark::Counter(2.0 * v.pairs() * cin * a, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["sites"] = static_cast<double>(v.n_out);
}
BENCHMARK(BM_SubmConvWidths)
    ->ArgNames({"level", "wide", "pass", "direct", "threads"})
    ->ArgsProduct({{0, 1, 2, 3, 4}, {0, 1}, {0, 1}, {0, 1}, {1}})
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);
