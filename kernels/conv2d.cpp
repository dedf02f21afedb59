#include "kernels/conv2d.h"

#include <algorithm>
#include <cstring>

#include "kernels/conv2d_at.h"
#include "kernels/conv2d_direct.h"
#include "kernels/conv2d_im2col.h"
#include "kernels/conv2d_reference.h"
#include "kernels/winograd.h"
#include "tensor/arena.h"
#include "tensor/error.h"
#include "tensor/work_counter.h"

namespace comac::kernels {

namespace {
// Auto takes Winograd F(4x4, 3x3) for 3x3 stride-1 pad-1 convs with 16 channels each way and
// at least kWinogradMinPixels output pixels (forward, input and weight gradients): bench_winograd
// has it 1.7-2.5x faster than im2col on every layer of UNetResNet34. On the narrow net's small
// maps (16x24 .. 20x32) it depends on how fast the GEMM is: under AVX-512 the im2col GEMM is
// about even with it in the forward (0.95-1.2x its time), so those stay im2col; with 32- or
// 16-byte vectors Winograd takes 0.5-0.85 of im2col's time there in all three passes (AVX2,
// portable), and the whole embedded frame 0.965 of its time (portable, BM_ComacFrame).
#if defined(__AVX512F__)
constexpr int64_t kWinogradMinPixels = 1024;
#else
constexpr int64_t kWinogradMinPixels = 384;
#endif
constexpr int64_t kWinogradMinChannels = 16;

bool is_winograd(ConvAlgo a) { return a == ConvAlgo::Winograd4 || a == ConvAlgo::Winograd2; }
int tile_of(ConvAlgo a) { return a == ConvAlgo::Winograd4 ? 4 : 2; }

// The descriptor's pre-op as the kernels take it: from the first channel of the x part.
ConvInputPreop kernel_preop(const ConvInput& in) {
  if (!in.preop) return {};
  return {in.preop->scale, in.preop->shift, in.head_channels};
}

// Checks the shape and input, resolves Auto; `where` names the entry point in errors.
ConvAlgo resolve(ConvAlgo algo, const Conv2dShape& s, const ConvInput& in, bool reads_input, const char* where) {
  conv2d_check(s, in);
  COMAC_CHECK(!reads_input || (in.x && (in.head_channels == 0 || in.head)), where, ": input part missing (x ",
              in.x ? "given" : "null", ", head of ", in.head_channels, " channels ", in.head ? "given" : "null",
              ") for ", s.str());
  if (algo == ConvAlgo::Auto) return conv2d_auto_algo(s, in);
  COMAC_CHECK(conv2d_algo_applies(algo, s, in), where, ": ", conv_algo_name(algo),
              algo == ConvAlgo::Direct ? " needs stride 1, at most 4 input channels and a whole output map, got "
                                       : " needs a 3x3 kernel, stride 1, padding 1 and a whole output map, got ",
              s.str(), in.pixels ? " with a pixel list" : "");
  return algo;
}

// The input as one tensor for the im2col and reference paths: x itself, or [head; pre(x)]
// stacked in the arena (the caller holds a scope on it).
// One pass's work: 2 FLOPs per multiply-add, Co x Ci x Kh x Kw of them per output pixel (as
// PyTorch's FlopCounterMode: the bias's adds not counted), plus 3 per pre-op input value (scale,
// shift, max) when the pass reads the input. Bytes: `floats` read and written, the pixel list,
// the pre-op's scale and shift.
work::Work pass_work(const Conv2dShape& s, const ConvInput& in, bool reads_input, int64_t floats) {
  const int64_t pixels = in.pixels ? in.pixels->count : s.N * s.Ho() * s.Wo();
  const int64_t preop_values = in.preop && reads_input ? s.N * (s.Ci - in.head_channels) * s.H * s.W : 0;
  return work::contraction(pixels * s.Co * s.Ci * s.Kh * s.Kw,
                           work::kFloat * (floats + (in.pixels ? 2 * pixels : 0) +
                                           (in.preop && reads_input ? 2 * (s.Ci - in.head_channels) : 0)),
                           3 * preop_values);
}
// The output's floats: the map, or the pixel list's rows.
int64_t y_floats(const Conv2dShape& s, const ConvInput& in) {
  return in.pixels ? in.pixels->count * s.Co : s.y_numel();
}

const float* whole_input(const ConvInput& in, const Conv2dShape& s, Arena& arena) {
  const ConvInputPreop pre = kernel_preop(in);
  const int64_t ca = in.head_channels;
  if (ca == 0 && !pre.scale) return in.x;
  float* x = arena.alloc<float>(static_cast<size_t>(s.x_numel()));
  const int64_t HW = s.H * s.W, cb = s.Ci - ca;
  for (int64_t n = 0; n < s.N; ++n)
    for (int64_t c = 0; c < s.Ci; ++c) {
      const float* src = c < ca ? in.head + (n * ca + c) * HW : in.x + (n * cb + c - ca) * HW;
      float* dst = x + (n * s.Ci + c) * HW;
      if (pre.scale && c >= pre.first) {
        const float sc = pre.scale[c - pre.first], sh = pre.shift[c - pre.first];
        for (int64_t i = 0; i < HW; ++i) dst[i] = std::max(src[i] * sc + sh, 0.0f);
      } else {
        std::memcpy(dst, src, sizeof(float) * static_cast<size_t>(HW));
      }
    }
  return x;
}
}  // namespace

const char* conv_algo_name(ConvAlgo a) {
  switch (a) {
    case ConvAlgo::Auto: return "auto";
    case ConvAlgo::Im2col: return "im2col";
    case ConvAlgo::Winograd4: return "winograd4";
    case ConvAlgo::Winograd2: return "winograd2";
    case ConvAlgo::Direct: return "direct";
    case ConvAlgo::Reference: return "reference";
  }
  return "?";
}

void conv2d_check(const Conv2dShape& s, const ConvInput& in) {
  conv2d_check(s);
  COMAC_CHECK(!in.preop || (in.preop->scale && in.preop->shift),
              "conv2d: a BN + ReLU pre-op needs its scale and shift both given: ", s.str());
  conv_parts_check(s, in.head_channels, kernel_preop(in), "conv2d");
  if (in.pixels) {
    COMAC_CHECK(in.pixels->count == 0 || in.pixels->rc, "conv2d: ", in.pixels->count, " pixels given as null");
    conv2d_at_check(s, in.head_channels, in.pixels->rc, in.pixels->count);
  }
}

ConvAlgo conv2d_auto_algo(const Conv2dShape& s, const ConvInput& in) {
  if (!in.pixels && winograd_applicable(s) && s.N * s.H * s.W >= kWinogradMinPixels &&
      s.Ci >= kWinogradMinChannels && s.Co >= kWinogradMinChannels)
    return ConvAlgo::Winograd4;
  if (!in.pixels && conv2d_direct_applicable(s) && s.Kh * s.Kw >= 9) return ConvAlgo::Direct;
  return ConvAlgo::Im2col;
}

int64_t conv2d_winograd_min_pixels() { return kWinogradMinPixels; }

bool conv2d_algo_applies(ConvAlgo algo, const Conv2dShape& s, const ConvInput& in) {
  if (algo == ConvAlgo::Direct) return conv2d_direct_applicable(s) && !in.pixels;
  return !is_winograd(algo) || (winograd_applicable(s) && !in.pixels);
}

void conv2d_forward(float* y, const ConvInput& in, const float* w, const float* b, const Conv2dShape& s,
                    ConvAlgo algo) {
  const ConvAlgo a = resolve(algo, s, in, true, "conv2d_forward");
  work::Count counted(pass_work(s, in, true, s.x_numel() + s.w_numel() + (b ? s.Co : 0) + y_floats(s, in)));
  const ConvInputPreop pre = kernel_preop(in);
  const int64_t ca = in.head_channels;
  if (in.pixels) {
    const ConvPixels& p = *in.pixels;
    if (a == ConvAlgo::Reference) conv2d_at_forward_reference(y, in.head, in.x, ca, w, b, p.rc, p.count, s, pre);
    else conv2d_at_forward(y, in.head, in.x, ca, w, b, p.rc, p.count, s, pre);
    return;
  }
  if (is_winograd(a)) return winograd_conv3x3_forward(y, in.head, in.x, ca, w, b, s, tile_of(a), pre);
  Arena& arena = thread_arena();
  Arena::Scope scope(arena);
  const float* x = whole_input(in, s, arena);
  if (a == ConvAlgo::Reference) conv2d_forward_reference(y, x, w, b, s);
  else if (a == ConvAlgo::Direct) conv2d_forward_direct(y, x, w, b, s);
  else conv2d_forward_im2col(y, x, w, b, s);
}

void conv2d_backward_input(const ConvInputGrad& dx, const float* dy, const float* w, const ConvInput& in,
                           const Conv2dShape& s, ConvAlgo algo) {
  const ConvAlgo a = resolve(algo, s, in, false, "conv2d_backward_input");
  const int64_t parts = (dx.head ? in.head_channels : 0) + (dx.x ? s.Ci - in.head_channels : 0);
  work::Count counted(pass_work(s, in, false, y_floats(s, in) + s.w_numel() + 2 * s.N * parts * s.H * s.W));
  const int64_t ca = in.head_channels;
  if (in.pixels) {
    const ConvPixels& p = *in.pixels;
    if (a == ConvAlgo::Reference) conv2d_at_backward_input_reference(dx.head, dx.x, ca, dy, w, p.rc, p.count, s);
    else conv2d_at_backward_input(dx.head, dx.x, ca, dy, w, p.rc, p.count, s);
    return;
  }
  if (is_winograd(a)) return winograd_conv3x3_backward_input(dx.head, dx.x, ca, dy, w, s, tile_of(a));
  auto run = [&](float* d) {
    if (a == ConvAlgo::Reference) conv2d_backward_input_reference(d, dy, w, s);
    else conv2d_backward_input_im2col(d, dy, w, s);
  };
  if (ca == 0) {
    if (dx.x) run(dx.x);
    return;
  }
  // Two parts: the gradient of the stacked input in scratch, then added into each part.
  Arena& arena = thread_arena();
  Arena::Scope scope(arena);
  float* d = arena.alloc<float>(static_cast<size_t>(s.x_numel()));
  std::memset(d, 0, sizeof(float) * static_cast<size_t>(s.x_numel()));
  run(d);
  const int64_t HW = s.H * s.W, cb = s.Ci - ca;
  for (int64_t n = 0; n < s.N; ++n) {
    const float* src = d + n * s.Ci * HW;
    if (dx.head)
      for (int64_t i = 0; i < ca * HW; ++i) dx.head[n * ca * HW + i] += src[i];
    if (dx.x)
      for (int64_t i = 0; i < cb * HW; ++i) dx.x[n * cb * HW + i] += src[ca * HW + i];
  }
}

void conv2d_backward_weight(float* dw, float* db, const float* dy, const ConvInput& in, const Conv2dShape& s,
                            ConvAlgo algo) {
  const ConvAlgo a = resolve(algo, s, in, true, "conv2d_backward_weight");
  work::Count counted(pass_work(s, in, true, y_floats(s, in) + s.x_numel() + 2 * s.w_numel() + (db ? 2 * s.Co : 0)));
  const ConvInputPreop pre = kernel_preop(in);
  const int64_t ca = in.head_channels;
  if (in.pixels) {
    const ConvPixels& p = *in.pixels;
    if (a == ConvAlgo::Reference)
      conv2d_at_backward_weight_reference(dw, db, dy, in.head, in.x, ca, p.rc, p.count, s, pre);
    else conv2d_at_backward_weight(dw, db, dy, in.head, in.x, ca, p.rc, p.count, s, pre);
    return;
  }
  if (is_winograd(a)) return winograd_conv3x3_backward_weight(dw, db, dy, in.head, in.x, ca, s, tile_of(a), pre);
  Arena& arena = thread_arena();
  Arena::Scope scope(arena);
  const float* x = whole_input(in, s, arena);
  if (a == ConvAlgo::Reference) conv2d_backward_weight_reference(dw, db, dy, x, s);
  else conv2d_backward_weight_im2col(dw, db, dy, x, s);
}

}  // namespace comac::kernels
