// One simulated frame: the LiDAR sweep in view, the camera image with shading and shadows, the
// label image and the labels (the scene is built once, outside the timing). Target: <= 50 ms at
// 480 x 302 on 2 threads (the target streams' paper size). Args: stream (0 sim-kitti, 1 s2s, 2 s2w), sequence index, width,
// height, threads.
#include <benchmark/benchmark.h>

#include <memory>

#include "comac/data/sim/simulator.h"
#include "tensor/threads.h"

using namespace comac;
using namespace comac::data;

namespace {
const char* kStreams[] = {"sim-kitti", "s2s", "s2w"};
}

static void BM_SimFrame(benchmark::State& state) {
  const int stream = static_cast<int>(state.range(0));
  const int seq = static_cast<int>(state.range(1));
  const int64_t W = state.range(2), H = state.range(3);
  set_num_threads(static_cast<int>(state.range(4)));
  StreamConfig cfg = builtin_stream(kStreams[stream], "train");
  SequenceSpec spec = cfg.sequences.at(seq);
  spec.frames = 1000;
  sim::SequenceSimulator sim(spec, W, H, class_set(cfg.classes));
  Frame f;
  int64_t index = 0, points = 0;
  sim.render(index++, f);  // warm: buffers sized, tables built
  for (auto _ : state) {
    sim.render(index, f);
    index = (index + 1) % spec.frames;
    points += f.num_points();
    benchmark::DoNotOptimize(f.image.data());
  }
  const double rays = static_cast<double>(W * H) + static_cast<double>(sim::lidar_rays(sim.lidar(), sim.camera()));
  state.counters["primary_rays/s"] = benchmark::Counter(rays, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["points"] = benchmark::Counter(static_cast<double>(points), benchmark::Counter::kAvgIterations);
  state.counters["image_bytes/s"] =
      benchmark::Counter(static_cast<double>(3 * W * H * sizeof(float)), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["threads"] = static_cast<double>(state.range(4));
  state.SetLabel(spec.name);
}
BENCHMARK(BM_SimFrame)
    ->ArgNames({"stream", "seq", "W", "H", "threads"})
    ->Args({0, 0, 620, 188, 2})   // sim-kitti day, its default size (half KITTI)
    ->Args({0, 0, 1241, 376, 2})  // sim-kitti day, KITTI's full size
    ->Args({1, 0, 480, 302, 2})  // s2s 01-Spring
    ->Args({1, 5, 480, 302, 2})  // s2s 02-Night (headlights, lamps)
    ->Args({1, 8, 480, 302, 2})  // s2s 01-Fog
    ->Args({1, 11, 480, 302, 2}) // s2s 05-Rain (blur, streaks)
    ->Args({2, 2, 480, 302, 2})  // s2w D-S-1 (Waymo-like LiDAR, 19k points)
    ->Args({1, 0, 480, 302, 1})
    ->Args({1, 0, 240, 151, 2})  // the embedded default size
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
