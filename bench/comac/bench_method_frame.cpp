// One adaptation frame of every method (Table 1's, the tiers and Latte) on the embedded preset's
// committed source model (checkpoints/embedded/source.ckpt) and real s2s target frames: the
// first frame of each of the 12 sequences at the 100-frame protocol, cycled, so every method
// runs on the weights and the data whose cost its runs report (EATA's and Pslabel's selections
// depend on the model's confidence, so fresh weights would time another method). The methods
// take the preset's settings, as `comac adapt` does. What `comac table --cost-bench FILE` reads
// for the cost-gain picture's ms/frame: all methods timed in one run on one host, interleaved
// (--benchmark_enable_random_interleaving), instead of each run's own wall clock under
// whatever else the host ran.
// Args: method (index into the label's list), threads.
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "comac/cli/adapt_common.h"
#include "comac/methods/method.h"
#include "comac/models/adapt_settings.h"
#include "tensor/threads.h"

using namespace comac;

namespace {
constexpr int64_t kFramesPerSequence = 100;  // the 100-frame protocol

// Table 1's order, then the tiers and Latte (beyond the paper). A fixed list, not the registry:
// LAME registers itself from another object's initialiser, after this file's may have run.
const std::vector<std::string>& timed_methods() {
  static const std::vector<std::string> m = {"source", "pslabel", "tent",  "lame", "xmuda_pl",
                                             "mmtta",  "mmtta_rs", "cotta", "eata", "eta",
                                             "comac",  "bn",       "comac-static", "latte"};
  return m;
}

struct Setup {
  models::SourceModel source;
  std::vector<data::Frame> frames;  // one per sequence
};

Setup& setup() {
  static Setup s = [] {
    Setup r{models::load_source_for_adapt(std::string(COMAC_SOURCE_DIR) + "/checkpoints/embedded/source.ckpt"), {}};
    data::Stream stream = comac::cli::target_stream(r.source.preset, "s2s", false, kFramesPerSequence);
    for (int64_t i = 0;; i += kFramesPerSequence) {
      stream.seek(i);
      data::Frame f;
      if (!stream.next(f)) break;
      r.frames.push_back(std::move(f));
    }
    return r;
  }();
  return s;
}
}  // namespace

static void BM_MethodFrame(benchmark::State& state) {
  const std::string name = timed_methods().at(static_cast<size_t>(state.range(0)));
  set_num_threads(static_cast<int>(state.range(1)));
  Setup& s = setup();
  auto method = methods::make_method(name, s.source, models::method_adapt_settings(s.source.preset, name), 1);
  const size_t n_frames = s.frames.size();
  // Warm over every frame once: each frame's sizes grow the pools and arenas the first time
  // (a warm-up of fewer frames left the first timed repetitions 30-60% slower than the rest).
  for (size_t i = 0; i < n_frames; ++i) method->step(s.frames[i]);
  size_t n = 0;
  for (auto _ : state) {
    methods::FrameResult r = method->step(s.frames[n % n_frames]);
    benchmark::DoNotOptimize(r.prob3d.data());
    ++n;
  }
  state.counters["points"] = static_cast<double>(s.frames[0].num_points());
  state.SetLabel(name);
}
BENCHMARK(BM_MethodFrame)
    ->ArgNames({"method", "threads"})
    ->Apply([](benchmark::internal::Benchmark* b) {
      const int64_t n = static_cast<int64_t>(timed_methods().size());
      for (int64_t m = 0; m < n; ++m)
        for (int threads : {1, 2}) b->Args({m, threads});
    })
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(3.0);
