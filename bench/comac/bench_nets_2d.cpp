// The 2D network's frame cost: xMUDA's UNetResNet34 at 302 x 480 (the paper preset) and a
// narrow embedded variant, forward (teacher: no grad, batch statistics, no dropout) and
// training step (student: forward with grad, gather at 20k random pixels, Linear(w0 -> 10)
// head, mean, backward, Adam), at 1 and 2 threads.
//
// Counters: fwd_GFLOP (conv + transposed-conv FLOPs of one forward, 2 per multiply-add),
// GFLOP/s of the forward FLOPs per iteration (a step does about 3x that work), peak_rss_MB
// (VmHWM of the process, reset before the benchmark by /proc/self/clear_refs), pool_peak_MB
// (StoragePool high water over the benchmark, free memory in its chunks included),
// pool_live_peak_MB (high water of the bytes in live tensors; the difference is fragmentation
// and chunk tails), pool_os_allocs (StoragePool chunks and slabs taken from the system per
// timed iteration: 0 in a warm loop), arena_MB (the thread arenas' capacity) and
// arena_os_allocs (arena chunks taken from the system per timed iteration: 0 in a warm loop).
//
// Peak RSS is a process-wide figure and the pool keeps its blocks, so run one benchmark per
// process for memory numbers (bench/comac/run_nets_2d.py does, waiting for idle CPUs).
//
// BM_UNet2D_Profile runs the training step under the op profiler and exports per op family the
// forward and backward milliseconds per step as counters (and prints the table to stderr).
#include <benchmark/benchmark.h>
#include <malloc.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>

#include "autograd/nn/linear.h"
#include "autograd/ops/basic.h"
#include "autograd/ops/gather.h"
#include "autograd/optim/optimizer.h"
#include "autograd/profile.h"
#include "autograd/tape.h"
#include "comac/models/unet_resnet.h"
#include "tensor/arena.h"
#include "tensor/random.h"
#include "tensor/storage.h"
#include "tensor/threads.h"

using namespace comac;

namespace {

struct NetCase {
  const char* name;
  models::UNetResNetConfig cfg;
  int64_t h, w;
};
const NetCase kCases[] = {
    {"UNetResNet34_302x480", {{64, 128, 256, 512}, {3, 4, 6, 3}, 0.4f}, 302, 480},
    {"Narrow16x1_151x240", {{16, 32, 64, 128}, {1, 1, 1, 1}, 0.4f}, 151, 240},
};
constexpr int64_t kPoints = 20000, kClasses = 10;

// Conv and transposed-conv FLOPs of one forward (the architecture in unet_resnet.h).
double forward_flops(const models::UNetResNetConfig& c, int64_t H, int64_t W) {
  auto conv = [](int64_t ci, int64_t co, int64_t k, int64_t h, int64_t w) { return 2.0 * ci * co * k * k * h * w; };
  int64_t h = (H + 15) / 16 * 16, w = (W + 15) / 16 * 16;
  const auto& wd = c.widths;
  double f = conv(3, wd[0], 7, h, w);
  int64_t hs[4], ws[4];
  h = (h - 1) / 2 + 1, w = (w - 1) / 2 + 1;  // max-pool 3x3/2 pad 1
  int64_t ci = wd[0];
  for (int s = 0; s < 4; ++s) {
    if (s > 0) h = (h - 1) / 2 + 1, w = (w - 1) / 2 + 1;
    for (int64_t b = 0; b < c.blocks[s]; ++b) {
      f += conv(ci, wd[s], 3, h, w) + conv(wd[s], wd[s], 3, h, w);
      if (ci != wd[s] || (s > 0 && b == 0)) f += conv(ci, wd[s], 1, h, w);
      ci = wd[s];
    }
    hs[s] = h, ws[s] = w;
  }
  const int64_t skip[4] = {wd[0], wd[0], wd[1], wd[2]}, from[4] = {wd[0], wd[1], wd[2], wd[3]};
  for (int s = 3; s >= 0; --s) {
    f += 2.0 * from[s] * skip[s] * 4 * hs[s] * ws[s];  // ConvT 2x2/2 on its input size
    const int64_t oh = s == 0 ? 2 * hs[0] : hs[s - 1], ow = s == 0 ? 2 * ws[0] : ws[s - 1];
    f += conv(2 * skip[s], skip[s], 3, oh, ow);
  }
  return f;
}

// What the read-out at the points saves: the last conv over the full padded map, less the
// same conv at kPoints pixels.
double last_conv_flops_saved(const models::UNetResNetConfig& c, int64_t H, int64_t W) {
  const double h = static_cast<double>((H + 15) / 16 * 16), w = static_cast<double>((W + 15) / 16 * 16);
  const double per_px = 2.0 * 2 * c.widths[0] * c.widths[0] * 9;
  return per_px * (h * w - kPoints);
}

// Sum over the thread arenas of their capacity (kernel scratch, kept like the pool's blocks)
// or of the chunks they took from the system.
double arena_sum(bool capacity) {
  auto one = [capacity] {
    return static_cast<double>(capacity ? thread_arena().capacity() : thread_arena().system_allocations());
  };
  double total = one();
#pragma omp parallel for num_threads(comac::num_threads()) schedule(static, 1) reduction(+ : total)
  for (int t = 0; t < comac::num_threads(); ++t)
    if (t > 0) total += one();  // team thread 0 is the calling thread, counted above
  return total;
}

double vm_hwm_mb() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;  // kB
  return -1.0;
}
// Gives cached memory back and restarts the peak-RSS and pool high-water marks.
void reset_memory_marks() {
  StoragePool::global().trim();
  malloc_trim(0);
  std::ofstream("/proc/self/clear_refs") << "5";
  StoragePool::global().reset_peak();
}

struct Bench {
  Rng rng{7};
  models::UNetResNet net;
  ag::Linear head;
  Tensor image;
  IntTensor pixels;
  std::unique_ptr<ag::Adam> adam;

  explicit Bench(const NetCase& c) : net(c.cfg, rng), head(c.cfg.feature_dim(), kClasses, rng) {
    image = Tensor::empty({1, 3, c.h, c.w});
    for (int64_t i = 0; i < image.numel(); ++i) image[i] = rng.uniform(0.0f, 1.0f);
    pixels = IntTensor::empty({kPoints, 2});
    for (int64_t i = 0; i < kPoints; ++i) {
      pixels[2 * i] = static_cast<int32_t>(rng.below(static_cast<uint64_t>(c.h)));
      pixels[2 * i + 1] = static_cast<int32_t>(rng.below(static_cast<uint64_t>(c.w)));
    }
    net.set_norm_mode(ag::NormMode::BatchStats);
    std::vector<ag::Parameter*> params = net.parameters();
    for (ag::Parameter* p : head.parameters()) params.push_back(p);
    adam = std::make_unique<ag::Adam>(params, ag::AdamOptions{.lr = 1.25e-5f});
  }
  bool at_points = false;  // the last conv at the points only (what Net2D runs), or the full map
  ag::Var features() { return at_points ? net.forward_at(image, pixels) : ag::gather_pixels(net.forward(image), pixels); }
  void forward() {
    ag::NoGradGuard ng;
    net.set_training(false);
    ag::Var f = features();
    benchmark::DoNotOptimize(f.value().data());
  }
  double adam_s = 0, zero_s = 0;  // optimizer time, accumulated (the profile reports it)
  void step() {
    net.set_training(true);
    ag::Var loss = ag::mean(head.forward(features()));
    ag::tape().backward(loss);
    const auto t0 = std::chrono::steady_clock::now();
    adam->step();
    const auto t1 = std::chrono::steady_clock::now();
    adam->zero_grad();
    const auto t2 = std::chrono::steady_clock::now();
    adam_s += std::chrono::duration<double>(t1 - t0).count();
    zero_s += std::chrono::duration<double>(t2 - t1).count();
  }
};

void run(benchmark::State& state, bool train) {
  const NetCase& c = kCases[state.range(0)];
  set_num_threads(static_cast<int>(state.range(1)));
  reset_memory_marks();
  Bench b(c);
  b.at_points = state.range(2) != 0;
  // Warm: pool, arenas, Adam moments (two passes: the second settles the pool's free lists).
  // Between frames the thread arenas are reset, as a frame loop does: the chunks they grew in
  // the first frame become one chunk of their high water.
  for (int i = 0; i < 2; ++i) {
    train ? b.step() : b.forward();
    reset_thread_arenas();
  }
  const uint64_t os0 = StoragePool::global().stats().os_allocations;
  const double arena0 = arena_sum(false);
  for (auto _ : state) {
    train ? b.step() : b.forward();
    reset_thread_arenas();
  }
  const PoolStats ps = StoragePool::global().stats();
  double fl = forward_flops(c.cfg, c.h, c.w);
  if (b.at_points) fl -= last_conv_flops_saved(c.cfg, c.h, c.w);
  state.SetLabel(c.name);
  state.counters["fwd_GFLOP"] = fl * 1e-9;
  state.counters["GFLOP/s"] = benchmark::Counter(fl * (train ? 3.0 : 1.0), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["peak_rss_MB"] = vm_hwm_mb();
  state.counters["pool_peak_MB"] = static_cast<double>(ps.peak_bytes) / (1 << 20);
  state.counters["pool_live_peak_MB"] = static_cast<double>(ps.peak_in_use) / (1 << 20);
  state.counters["arena_MB"] = arena_sum(true) / (1 << 20);
  state.counters["arena_os_allocs"] = (arena_sum(false) - arena0) / static_cast<double>(std::max<int64_t>(1, state.iterations()));
  state.counters["pool_os_allocs"] =
      static_cast<double>(ps.os_allocations - os0) / static_cast<double>(std::max<int64_t>(1, state.iterations()));
  state.counters["threads"] = static_cast<double>(state.range(1));
  state.counters["at_points"] = b.at_points ? 1.0 : 0.0;
}

}  // namespace

// args: case (0 = UNetResNet34 302x480, 1 = narrow 151x240), threads, at_points (1: the last
// conv at the 20k points only, as Net2D runs it; 0: the full map, then the read-out).
static void BM_UNet2D_Forward(benchmark::State& state) { run(state, false); }
static void BM_UNet2D_TrainStep(benchmark::State& state) { run(state, true); }
BENCHMARK(BM_UNet2D_Forward)->ArgNames({"net", "threads", "at_points"})->ArgsProduct({{0, 1}, {1, 2}, {0, 1}})
    ->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_UNet2D_TrainStep)->ArgNames({"net", "threads", "at_points"})->ArgsProduct({{0, 1}, {1, 2}, {0, 1}})
    ->UseRealTime()->Unit(benchmark::kMillisecond);

// Per op family: forward and backward ms per training step (forward ops under the op profiler
// are charged the time since the previous op, so module glue is included).
static void BM_UNet2D_Profile(benchmark::State& state) {
  const NetCase& c = kCases[state.range(0)];
  set_num_threads(static_cast<int>(state.range(1)));
  Bench b(c);
  b.at_points = true;  // as Net2D runs it
  b.step();
  b.step();
  ag::OpProfile prof;
  b.adam_s = b.zero_s = 0;
  {
    ag::ProfileScope scope(prof);
    for (auto _ : state) {
      prof.mark();
      b.step();
    }
  }
  const double it = static_cast<double>(state.iterations());
  std::fprintf(stderr, "\n%s, %d threads, ms per step:\n%-18s %9s %9s %6s\n", c.name, num_threads(), "op", "forward",
               "backward", "calls");
  double tf = 0, tb = 0;
  for (int i = 0; i < prof.size(); ++i) {
    const ag::OpTimes& o = prof[i];
    std::fprintf(stderr, "%-18s %9.1f %9.1f %6.0f\n", o.op, 1e3 * o.forward_s / it, 1e3 * o.backward_s / it,
                 o.forward_calls / it);
    tf += o.forward_s, tb += o.backward_s;
    std::string key(o.op);
    for (char& ch : key)
      if (ch == ' ' || ch == '/') ch = '_';
    state.counters["fwd_ms_" + key] = 1e3 * o.forward_s / it;
    state.counters["bwd_ms_" + key] = 1e3 * o.backward_s / it;
  }
  std::fprintf(stderr, "%-18s %9.1f %9.1f\n", "total", 1e3 * tf / it, 1e3 * tb / it);
  std::fprintf(stderr, "%-18s %9.1f\n%-18s %9.1f\n", "adam step", 1e3 * b.adam_s / it, "zero_grad", 1e3 * b.zero_s / it);
  state.counters["adam_ms"] = 1e3 * b.adam_s / it;
  state.counters["zero_grad_ms"] = 1e3 * b.zero_s / it;
  state.SetLabel(c.name);
}
BENCHMARK(BM_UNet2D_Profile)->ArgNames({"net", "threads"})->ArgsProduct({{0, 1}, {1, 2}})
    ->UseRealTime()->Unit(benchmark::kMillisecond)->Iterations(3);
