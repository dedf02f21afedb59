// conv2d and conv_transpose2d (2x2 stride 2) at every distinct layer shape of xMUDA's
// UNetResNet34 on a 480x302 image and of the embedded preset's narrow net on its 240x151
// image, batch 1, at 1 and 2 threads; conv2d also each gradient alone. Counters: FLOP/s (2 per
// multiply-add; forward+backward counts the forward, the input gradient and the weight
// gradient, a gradient alone its own), the thread count, and page_faults per iteration. Buffers are allocated and
// touched once before the timed loop, and kernel scratch comes from the per-thread arenas,
// which keep their pages: the loop shows the steady state (page_faults ~ 0 after the first
// iteration grew the arenas).
//
// Shapes (docs/networks.md): the encoder as given for the 302x480 crop (conv1 at full
// resolution, layer1..4 at 151x240, 76x120, 38x60, 19x30 after the 3x3/2 max-pool); the
// decoder's last two levels run at the padded sizes 152x240 and 304x480 (xMUDA pads the image
// to a multiple of 16, which is what lets each transposed conv meet its skip connection).
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <string>
#include <utility>
#include <vector>

#include "kernels/conv2d.h"
#include "kernels/conv_transpose2d.h"
#include "tensor/random.h"
#include "tensor/tensor.h"
#include "tensor/threads.h"

using namespace comac;
using namespace comac::kernels;

namespace {

struct ConvLayer {
  const char* role;
  int64_t ci, co, k, stride, h, w;
  bool bias;
};
// Encoder convs carry no bias (followed by BN); decoder convs do.
const std::vector<ConvLayer> kConvLayers = {
    {"enc_conv1", 3, 64, 7, 1, 302, 480, false},
    {"enc_layer1", 64, 64, 3, 1, 151, 240, false},
    {"enc_layer2_down3x3", 64, 128, 3, 2, 151, 240, false},
    {"enc_layer2_down1x1", 64, 128, 1, 2, 151, 240, false},
    {"enc_layer2", 128, 128, 3, 1, 76, 120, false},
    {"enc_layer3_down3x3", 128, 256, 3, 2, 76, 120, false},
    {"enc_layer3_down1x1", 128, 256, 1, 2, 76, 120, false},
    {"enc_layer3", 256, 256, 3, 1, 38, 60, false},
    {"enc_layer4_down3x3", 256, 512, 3, 2, 38, 60, false},
    {"enc_layer4_down1x1", 256, 512, 1, 2, 38, 60, false},
    {"enc_layer4", 512, 512, 3, 1, 19, 30, false},
    {"dec_level3", 512, 256, 3, 1, 38, 60, true},
    {"dec_level2", 256, 128, 3, 1, 76, 120, true},
    {"dec_level1", 128, 64, 3, 1, 152, 240, true},
    {"dec_level0", 128, 64, 3, 1, 304, 480, true},
    // The embedded preset's net (widths 16-128, one block a stage) on its padded 160x240
    // target image: the stem, the encoder after the max-pool at 80x120, the decoder.
    {"emb_conv1", 3, 16, 7, 1, 160, 240, false},
    {"emb_layer1", 16, 16, 3, 1, 80, 120, false},
    {"emb_layer2_down3x3", 16, 32, 3, 2, 80, 120, false},
    {"emb_layer2_down1x1", 16, 32, 1, 2, 80, 120, false},
    {"emb_layer2", 32, 32, 3, 1, 40, 60, false},
    {"emb_layer3_down3x3", 32, 64, 3, 2, 40, 60, false},
    {"emb_layer3_down1x1", 32, 64, 1, 2, 40, 60, false},
    {"emb_layer3", 64, 64, 3, 1, 20, 30, false},
    {"emb_layer4_down3x3", 64, 128, 3, 2, 20, 30, false},
    {"emb_layer4_down1x1", 64, 128, 1, 2, 20, 30, false},
    {"emb_layer4", 128, 128, 3, 1, 10, 15, false},
    {"emb_dec_level3", 128, 64, 3, 1, 20, 30, true},
    {"emb_dec_level2", 64, 32, 3, 1, 40, 60, true},
    {"emb_dec_level1", 32, 16, 3, 1, 80, 120, true},
    {"emb_dec_level0", 32, 16, 3, 1, 160, 240, true},
};

struct ConvTLayer {
  const char* role;
  int64_t ci, co, h, w;  // input size; the output is 2h x 2w
};
const std::vector<ConvTLayer> kConvTLayers = {
    {"dec_up3", 512, 256, 19, 30},
    {"dec_up2", 256, 128, 38, 60},
    {"dec_up1", 128, 64, 76, 120},
    {"dec_up0", 64, 64, 152, 240},
    {"emb_dec_up3", 128, 64, 10, 15},
    {"emb_dec_up2", 64, 32, 20, 30},
    {"emb_dec_up1", 32, 16, 40, 60},
    {"emb_dec_up0", 16, 16, 80, 120},
};

Tensor filled(const Shape& s, Rng& rng) {
  Tensor t = Tensor::empty(s);
  for (int64_t i = 0; i < t.numel(); ++i) t[i] = rng.uniform(-1.0f, 1.0f);
  return t;
}

Conv2dShape shape_of(const ConvLayer& l) {
  return {.N = 1, .Ci = l.ci, .H = l.h, .W = l.w, .Co = l.co, .Kh = l.k, .Kw = l.k, .stride_h = l.stride,
          .stride_w = l.stride, .pad_h = l.k / 2, .pad_w = l.k / 2};
}

// Minor page faults of the process so far (first touches of fresh pages).
double minor_faults() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_minflt);
}

// faults0: minor_faults() just before the timed loop; "page_faults" per iteration shows the
// steady state touches no fresh memory.
void set_counters(benchmark::State& state, double flops, int threads, double faults0) {
  state.counters["FLOP/s"] = benchmark::Counter(flops, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["threads"] = threads;
  state.counters["page_faults"] = benchmark::Counter(minor_faults() - faults0, benchmark::Counter::kAvgIterations);
}

// What a conv benchmark times: the forward, the forward and both gradients, or one gradient
// alone (PyTorch's autograd.grad of one input on a kept graph is the same work).
enum class Pass { Forward, ForwardBackward, InputGrad, WeightGrad };

void run_conv(benchmark::State& state, const ConvLayer& l, int threads, Pass pass) {
  set_num_threads(threads);
  const Conv2dShape s = shape_of(l);
  Rng rng(1);
  Tensor x = filled({s.N, s.Ci, s.H, s.W}, rng), w = filled({s.Co, s.Ci, s.Kh, s.Kw}, rng);
  Tensor b = filled({s.Co}, rng), y = Tensor::zeros({s.N, s.Co, s.Ho(), s.Wo()});
  Tensor dy = filled(y.shape(), rng), dx = Tensor::zeros(x.shape()), dw = Tensor::zeros(w.shape());
  Tensor db = Tensor::zeros({s.Co});
  const float* bias = l.bias ? b.data() : nullptr;
  float* dbias = l.bias ? db.data() : nullptr;
  const bool fwd = pass == Pass::Forward || pass == Pass::ForwardBackward;
  const bool din = pass == Pass::ForwardBackward || pass == Pass::InputGrad;
  const bool dwt = pass == Pass::ForwardBackward || pass == Pass::WeightGrad;
  const double faults0 = minor_faults();
  for (auto _ : state) {
    if (fwd) conv2d_forward(y.data(), {.x = x.data()}, w.data(), bias, s);
    if (din) conv2d_backward_input({.x = dx.data()}, dy.data(), w.data(), {}, s);
    if (dwt) conv2d_backward_weight(dw.data(), dbias, dy.data(), {.x = x.data()}, s);
    benchmark::DoNotOptimize(y.data());
    benchmark::DoNotOptimize(dx.data());
    benchmark::DoNotOptimize(dw.data());
  }
  set_counters(state, s.flops() * (fwd + din + dwt), threads, faults0);
}

void run_convt(benchmark::State& state, const ConvTLayer& l, int threads, bool backward) {
  set_num_threads(threads);
  const ConvTranspose2dShape s{.N = 1, .Ci = l.ci, .H = l.h, .W = l.w, .Co = l.co};
  Rng rng(2);
  Tensor x = filled({s.N, s.Ci, s.H, s.W}, rng), w = filled({s.Ci, s.Co, 2, 2}, rng), b = filled({s.Co}, rng);
  Tensor y = Tensor::zeros({s.N, s.Co, s.Ho(), s.Wo()}), dy = filled(y.shape(), rng);
  Tensor dx = Tensor::zeros(x.shape()), dw = Tensor::zeros(w.shape()), db = Tensor::zeros({s.Co});
  const double faults0 = minor_faults();
  for (auto _ : state) {
    conv_transpose2d_forward(y.data(), x.data(), w.data(), b.data(), s);
    if (backward) {
      conv_transpose2d_backward_input(dx.data(), dy.data(), w.data(), s);
      conv_transpose2d_backward_weight(dw.data(), db.data(), dy.data(), x.data(), s);
    }
    benchmark::DoNotOptimize(y.data());
    benchmark::DoNotOptimize(dw.data());
  }
  set_counters(state, s.flops() * (backward ? 3.0 : 1.0), threads, faults0);
}

std::string conv_name(const ConvLayer& l) {
  return std::to_string(l.k) + "x" + std::to_string(l.k) + "_" + std::to_string(l.ci) + "to" +
         std::to_string(l.co) + "_s" + std::to_string(l.stride) + "_1x" + std::to_string(l.ci) + "x" +
         std::to_string(l.h) + "x" + std::to_string(l.w) + "_" + l.role;
}
std::string convt_name(const ConvTLayer& l) {
  return "2x2_" + std::to_string(l.ci) + "to" + std::to_string(l.co) + "_s2_1x" + std::to_string(l.ci) + "x" +
         std::to_string(l.h) + "x" + std::to_string(l.w) + "_" + l.role;
}

// Names: BM_Conv2d{Forward,ForwardBackward,InputGrad,WeightGrad}/<k>x<k>_<ci>to<co>_s<stride>_
// <input NCHW>_<role>/threads:<t>; BM_ConvTranspose2d{Forward,ForwardBackward}/...
const bool kRegistered = [] {
  const std::pair<Pass, const char*> passes[] = {{Pass::Forward, "Forward/"},
                                                 {Pass::ForwardBackward, "ForwardBackward/"},
                                                 {Pass::InputGrad, "InputGrad/"},
                                                 {Pass::WeightGrad, "WeightGrad/"}};
  for (const auto& [pass, name] : passes) {
    for (const ConvLayer& l : kConvLayers)
      for (int t : {1, 2})
        benchmark::RegisterBenchmark(("BM_Conv2d" + std::string(name) + conv_name(l) + "/threads:" + std::to_string(t)).c_str(),
                                     [l, t, pass](benchmark::State& st) { run_conv(st, l, t, pass); })
            ->UseRealTime()
            ->Unit(benchmark::kMillisecond);
    if (pass == Pass::InputGrad || pass == Pass::WeightGrad) continue;
    const bool bwd = pass == Pass::ForwardBackward;
    for (const ConvTLayer& l : kConvTLayers)
      for (int t : {1, 2})
        benchmark::RegisterBenchmark(
            ("BM_ConvTranspose2d" + std::string(name) + convt_name(l) + "/threads:" + std::to_string(t)).c_str(),
            [l, t, bwd](benchmark::State& st) { run_convt(st, l, t, bwd); })
            ->UseRealTime()
            ->Unit(benchmark::kMillisecond);
  }
  return true;
}();

}  // namespace
