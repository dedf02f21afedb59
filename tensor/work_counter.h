// Work counting for the roofline (docs/performance.md, Roofline): each kernel entry point adds
// the floating-point operations it does and the bytes it must move at least (its inputs read
// once, its outputs written once; an accumulated output both) to the sink open on the calling
// thread, which a stage of the per-frame cost table opens (comac/util/stage_timer.h). A
// multiply-add counts 2 FLOPs. Counting reads sizes only, never data, so results keep their bits.
//
// With no sink open, a count is one thread-local load. While one entry point counts, the sink
// is hidden, so the kernels it calls (a convolution's GEMMs) are not counted again; kernels run
// on other threads than the one that opened the stage add nothing (the entry point counted the
// whole call on its own thread).
#pragma once
#include <cstdint>

namespace comac::work {

struct Work {
  int64_t flops = 0;
  int64_t bytes = 0;
  // Of `flops`, those in the multiply-adds of contractions (convolutions, sparse convolutions,
  // linear layers, GEMMs): what PyTorch's FlopCounterMode counts, the rest being element work.
  int64_t contraction_flops = 0;
  Work& operator+=(const Work& o) {
    flops += o.flops;
    bytes += o.bytes;
    contraction_flops += o.contraction_flops;
    return *this;
  }
  friend Work operator+(Work a, const Work& b) { return a += b; }
};

constexpr int64_t kFloat = 4;  // bytes per float32 (and per int32 index)

// n elements of `flops_each` FLOPs, reading `arrays_read` float arrays of n and writing
// `arrays_written` (an accumulated array counts as one of each).
inline Work per_element(int64_t n, int64_t flops_each, int64_t arrays_read, int64_t arrays_written) {
  return {n * flops_each, n * kFloat * (arrays_read + arrays_written)};
}

// A contraction's `macs` multiply-adds (2 FLOPs each), plus `extra_flops` of element work done
// on the way (a fused pre-op), moving `bytes`.
inline Work contraction(int64_t macs, int64_t bytes, int64_t extra_flops = 0) {
  return {2 * macs + extra_flops, bytes, 2 * macs};
}

namespace detail {
inline constinit thread_local Work* t_sink = nullptr;
}

// Routes this thread's counts into `w` for the life of the scope, then back to the sink before.
class Sink {
 public:
  explicit Sink(Work& w) : prev_(detail::t_sink) { detail::t_sink = &w; }
  ~Sink() { detail::t_sink = prev_; }
  Sink(const Sink&) = delete;
  Sink& operator=(const Sink&) = delete;

 private:
  Work* prev_;
};

// One kernel call's work, counted when a sink is open; the kernels it calls meanwhile add nothing.
class Count {
 public:
  explicit Count(const Work& w) : w_(detail::t_sink) {
    if (!w_) return;
    *w_ += w;
    detail::t_sink = nullptr;
  }
  ~Count() {
    if (w_) detail::t_sink = w_;
  }
  Count(const Count&) = delete;
  Count& operator=(const Count&) = delete;

 private:
  Work* w_;
};

// Whether a sink is open on this thread (for counts that take a loop to work out).
inline bool counting() { return detail::t_sink != nullptr; }

}  // namespace comac::work
