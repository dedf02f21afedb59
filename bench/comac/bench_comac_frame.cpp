// One frame of CoMAC adaptation (teacher on the raw input and every view for both modalities,
// iMPA/xMPF, queues, student forward, contrastive loss, backward, Adam, EMA) at the embedded
// and the paper preset, on simulated s2s target frames at the preset's camera size. The
// networks are freshly initialised (cost does not depend on the weights) with source
// statistics taken from their own features, so no checkpoint is needed. Each stage of the
// method's timer is a counter (ms per frame), with its GFLOP and GB when it counted work;
// the frame total is the iteration time.
// Args: preset (0 embedded, 1 paper), threads, teacher_jobs (below), tier: 0 the paper's
// learning frame, 1 comac-static (lr 0: forward only, no student loss, backward, Adam or EMA).
#include <benchmark/benchmark.h>

#include <map>
#include <string>
#include <vector>

#include "comac/methods/method.h"
#include "bench/comac/frame_setup.h"
#include "tensor/threads.h"

using namespace comac;
using comac::bench::FrameSetup;
using comac::bench::frame_setup;
using comac::bench::kFrames;


static void BM_ComacFrame(benchmark::State& state) {
  set_num_threads(static_cast<int>(state.range(1)));
  FrameSetup& s = frame_setup(static_cast<int>(state.range(0)));
  const json::Value& adapt = s.source.preset.adapt;
  json::Value settings = adapt.is_object() && adapt.has("comac") ? adapt.at("comac") : json::Value::object();
  // comac-static takes the preset's comac settings itself, its lr 0 over them.
  auto method = state.range(3) ? methods::make_method("comac-static", s.source, json::Value(), 1)
                               : methods::make_method("comac", s.source, settings, 1);
  const methods::JobMode teachers[3] = {methods::JobMode::Off, methods::JobMode::On, methods::JobMode::Auto};
  method->set_frame_schedule({.teacher_jobs = teachers[state.range(2)]});
  // warm: queues, pools, arenas, and "auto"'s four trial frames
  for (int i = 0; i < 5; ++i) method->step(s.frames[i % kFrames]);
  method->timer().clear();
  int64_t n = 0;
  for (auto _ : state) {
    methods::FrameResult r = method->step(s.frames[n % kFrames]);
    benchmark::DoNotOptimize(r.prob3d.data());
    ++n;
  }
  const StageTimer& t = method->timer();
  // The roofline's counts per frame (tensor/work_counter.h): each stage's GFLOP and least GB
  // moved beside its ms, and the frame's sums (bench/roofline_report.py reads them).
  work::Work frame;
  const double per = 1e-9 / static_cast<double>(n);
  for (int i = 0; i < t.size(); ++i) {
    const StageTimer::Stage& st = t.stage(i);
    state.counters[std::string("ms_") + st.name] = st.total_ms / static_cast<double>(n);
    if (st.work.flops == 0) continue;
    state.counters[std::string("gflop_") + st.name] = static_cast<double>(st.work.flops) * per;
    state.counters[std::string("gbyte_") + st.name] = static_cast<double>(st.work.bytes) * per;
    frame += st.work;
  }
  state.counters["gflop_frame"] = static_cast<double>(frame.flops) * per;
  state.counters["gbyte_frame"] = static_cast<double>(frame.bytes) * per;
  state.counters["points"] = static_cast<double>(s.frames[0].num_points());
  state.SetLabel(s.source.preset.name);
}
// teacher_jobs: the run's teacher_jobs (RunOptions), 0 off (teacher forwards in turn over the team),
// 1 on (as jobs, one thread each), 2 auto (the preset default: tried, then the faster kept).
BENCHMARK(BM_ComacFrame)
    ->ArgNames({"preset", "threads", "teacher_jobs", "tier"})
    ->Apply([](benchmark::internal::Benchmark* b) {
      for (int preset : {0, 1}) {
        b->Args({preset, 1, 0, 0});  // one thread: the three are the same
        for (int jobs : {0, 1, 2}) b->Args({preset, 2, jobs, 0});
        for (int threads : {1, 2}) b->Args({preset, threads, 2, 1});  // comac-static beside them
      }
    })
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(8.0);
