// xMUDA's UNetSCN (m = 16, 7 levels) on a frame's points: voxelization, every kernel map and
// the forward each iteration (the frame is new every time: nothing is cached across
// iterations), and a training step (forward + backward + Adam). Args: frame, threads. Driven
// through models::Net3D, the owner of the voxelization and the maps (its linear head adds
// m x classes multiply-adds per point, nothing beside the UNet).
#include <benchmark/benchmark.h>

#include "autograd/ops/basic.h"
#include "autograd/optim/optimizer.h"
#include "autograd/tape.h"
#include "bench/common/bench_frames.h"
#include "comac/models/preset.h"
#include "comac/models/net3d.h"
#include "tensor/storage.h"
#include "tensor/threads.h"

using namespace comac;

namespace {
// The 3D net around a backbone configuration (the heads: 11 classes, as the presets).
models::Net3D make_net(const models::UNetSCNConfig& scn, Rng& rng) {
  models::Net3DConfig c;
  c.scn = scn;
  return models::Net3D(c, rng);
}

double unet_flops(models::Net3D& net) {
  // 2 * pairs * Cin * Cout summed over the convs of one forward.
  sparse::MapCache& maps = net.maps();
  const models::UNetSCNConfig& cfg = net.config().scn;
  const int64_t m = cfg.m;
  double f = 2.0 * maps.subm(0).rulebook_pairs() * 1 * m;
  for (int l = 0; l < cfg.levels; ++l) {
    const double a = m * (l + 1), b = a + m, p = static_cast<double>(maps.subm(l).rulebook_pairs());
    f += 2.0 * p * a * a;
    if (l + 1 < cfg.levels) {
      const double d = static_cast<double>(maps.down(l).num_in);
      f += 2.0 * d * a * b * 2 + 2.0 * p * 2 * a * a;
    }
  }
  return f;
}

void setup(benchmark::State& state, const bench::BenchFrame& f) {
  set_num_threads(static_cast<int>(state.range(1)));
  state.SetLabel(f.name);
}

void counters(benchmark::State& state, models::Net3D& net, double passes) {
  state.counters["FLOP/s"] =
      benchmark::Counter(passes * unet_flops(net), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["points"] = static_cast<double>(net.voxelization().num_points);
  state.counters["voxels"] = static_cast<double>(net.voxelization().num_voxels);
  state.counters["nbr_per_voxel"] =
      static_cast<double>(net.maps().subm(0).rulebook_pairs()) / net.voxelization().num_voxels;
}
}  // namespace

// Args: frame, threads, tape (0: under NoGradGuard, inference; 1: recording the backward as
// training does, the tape dropped after each forward).
static void BM_UNetSCNForward(benchmark::State& state) {
  const bench::BenchFrame& f = bench::bench_frame(state.range(0));
  const bool record = state.range(2) != 0;
  Rng rng(1);
  models::UNetSCNConfig cfg;
  cfg.voxelize.shift_to_min = f.shift_to_min;
  models::Net3D net = make_net(cfg, rng);
  setup(state, f);
  auto forward = [&] {
    ag::NoGradGuard g;
    if (record) ag::tape().set_grad_enabled(true);
    ag::Var out = net.forward(f.points).features;
    benchmark::DoNotOptimize(out.value().data());
    ag::tape().reset();
  };
  for (int warm = 0; warm < 2; ++warm) forward();  // pool blocks, tables, arenas
  for (auto _ : state) forward();
  counters(state, net, 1.0);
}
BENCHMARK(BM_UNetSCNForward)
    ->ArgNames({"frame", "threads", "tape"})
    ->ArgsProduct({{0, 1, 2}, {1, 2}, {0, 1}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// Forward with the tape, backward of a scalar loss on the features, one Adam step.
static void BM_UNetSCNTrainStep(benchmark::State& state) {
  const bench::BenchFrame& f = bench::bench_frame(state.range(0));
  Rng rng(1);
  models::UNetSCNConfig cfg;
  cfg.voxelize.shift_to_min = f.shift_to_min;
  models::Net3D net = make_net(cfg, rng);
  ag::Adam opt(net.parameters());
  setup(state, f);
  auto step = [&] {
    opt.zero_grad();
    ag::Var out = net.forward(f.points).features;
    ag::tape().backward(ag::mean(out));
    opt.step();
  };
  for (int warm = 0; warm < 2; ++warm) step();  // gradients, Adam moments, pool blocks
  for (auto _ : state) step();
  counters(state, net, 3.0);
  state.counters["parameters"] = static_cast<double>(net.backbone().num_parameters());
}
BENCHMARK(BM_UNetSCNTrainStep)->ArgNames({"frame", "threads"})->ArgsProduct({{0, 1, 2}, {1, 2}})->UseRealTime()->Unit(benchmark::kMillisecond);

// The embedded preset's UNetSCN (m = 8, 5 levels, 10 cm voxels) on the real KITTI frame:
// forward under no-grad (the teacher) and a training step (the student), with the pool's
// peak (what the process holds for tensors) over the timed loop. Args: step (0 forward,
// 1 training step), threads.
static void BM_UNetSCNEmbedded(benchmark::State& state) {
  const bench::BenchFrame& f = bench::bench_frame(1);
  Rng rng(1);
  models::UNetSCNConfig cfg = models::load_preset("embedded").net3d.scn;
  cfg.voxelize.shift_to_min = f.shift_to_min;
  models::Net3D net = make_net(cfg, rng);
  ag::Adam opt(net.parameters());
  setup(state, f);
  const bool train = state.range(0) != 0;
  auto run = [&] {
    if (train) {
      opt.zero_grad();
      ag::Var out = net.forward(f.points).features;
      ag::tape().backward(ag::mean(out));
      opt.step();
    } else {
      ag::NoGradGuard g;
      ag::Var out = net.forward(f.points).features;
      benchmark::DoNotOptimize(out.value().data());
    }
    ag::tape().reset();
  };
  for (int warm = 0; warm < 2; ++warm) run();
  StoragePool::global().reset_peak();
  for (auto _ : state) run();
  counters(state, net, train ? 3.0 : 1.0);
  state.counters["pool_peak_MB"] = static_cast<double>(StoragePool::global().stats().peak_bytes) / 1048576.0;
}
BENCHMARK(BM_UNetSCNEmbedded)->ArgNames({"step", "threads"})->ArgsProduct({{0, 1}, {1, 2}})->UseRealTime()->Unit(benchmark::kMillisecond);
