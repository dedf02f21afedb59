#include "kernels/conv2d_direct.h"

#include <algorithm>
#include <cstring>

#include "kernels/conv_common.h"
#include "tensor/arena.h"
#include "tensor/error.h"
#include "tensor/threads.h"

// 32-bit ARM: GCC vectorises float arithmetic with NEON only under -funsafe-math-optimizations
// (ARMv7 NEON flushes denormals to zero); for this file's multiply-adds, one per lane, the one
// difference it makes is that a denormal product or sum becomes zero (see sparse_conv/pair_fma.cpp).
#if defined(__ARM_NEON) && !defined(__aarch64__)
#pragma GCC optimize("unsafe-math-optimizations")
#endif

namespace comac::kernels {

namespace {
// Register tile: P output pixels (whole vectors) x CB output channels, CB * P / lanes
// accumulators, within the 32 (AVX-512) or 16 vector registers. AArch64 (32 128-bit
// registers): 8 pixels x 8 channels, 16 accumulators, two input vectors and the 8 weights
// (each in a register for fmla by element) 26; 12 x 8 came to 35 and spilled three
// accumulators in the kx loop (aarch64-linux-gnu-g++ 12 -O3, objdump). XNNPACK's aarch64 f32
// tile is 6 x 8. ARMv7 NEON (16 quad registers): 8 pixels x 4 channels, 8 accumulators, two
// input vectors and the weights (XNNPACK's 4 x 8 on 32-bit ARM).
#if defined(__AVX512F__)
constexpr int kP = 48, kCB = 8;
#elif defined(__AVX2__)
constexpr int kP = 24, kCB = 4;
#elif defined(__aarch64__)
constexpr int kP = 8, kCB = 8;
#elif defined(__ARM_NEON)
constexpr int kP = 8, kCB = 4;
#elif defined(__riscv) && !defined(__riscv_vector)
constexpr int kP = 4, kCB = 4;
#else
constexpr int kP = 8, kCB = 4;
#endif
// The tile's pixel loops: vector lanes (omp simd) where the target has vectors. Scalar RISC-V
// (RV64GC) has none, and there GCC leaves an omp simd loop rolled, its accumulators in memory:
// unrolled instead, the 4 x 4 tile's 16 accumulators stay in the 32 FP registers (8 x 4 spilled
// 13 of them: riscv64-linux-gnu-g++ 12 -O3, scripts/tile_asm.py).
#if defined(__riscv) && !defined(__riscv_vector)
#define COMAC_TILE_LANES _Pragma("GCC unroll 16")
#else
#define COMAC_TILE_LANES _Pragma("omp simd")
#endif

// One tile: y[c * ldy + p] for c < cb_valid, p < p_valid, from the padded input rows x
// (x + ci * ld_ch + (oy + ky) * ld_row + ox0 is the tap (ci, ky, 0) of pixel ox0) and the
// block's weights wt [(ci * Kh + ky) * Kw + kx][kCB].
void tile(float* __restrict y, int64_t ldy, int64_t cb_valid, int64_t p_valid, const float* __restrict x,
          int64_t ld_row, int64_t ld_ch, const float* __restrict wt, const float* __restrict bias, int64_t Ci,
          int64_t Kh, int64_t Kw) {
  float acc[kCB][kP];
#pragma GCC unroll 16
  for (int c = 0; c < kCB; ++c)
COMAC_TILE_LANES
    for (int p = 0; p < kP; ++p) acc[c][p] = bias[c];
  for (int64_t ci = 0; ci < Ci; ++ci)
    for (int64_t ky = 0; ky < Kh; ++ky) {
      const float* xr = x + ci * ld_ch + ky * ld_row;
      const float* wr = wt + (ci * Kh + ky) * Kw * kCB;
      for (int64_t kx = 0; kx < Kw; ++kx) {
#pragma GCC unroll 16
        for (int c = 0; c < kCB; ++c) {
          const float wv = wr[kx * kCB + c];
COMAC_TILE_LANES
          for (int p = 0; p < kP; ++p) acc[c][p] += wv * xr[kx + p];
        }
      }
    }
  if (cb_valid == kCB && p_valid == kP) {
#pragma GCC unroll 16
    for (int c = 0; c < kCB; ++c)
COMAC_TILE_LANES
      for (int p = 0; p < kP; ++p) y[c * ldy + p] = acc[c][p];
    return;
  }
  for (int64_t c = 0; c < cb_valid; ++c)
    for (int64_t p = 0; p < p_valid; ++p) y[c * ldy + p] = acc[c][p];
}
}  // namespace

bool conv2d_direct_applicable(const Conv2dShape& s) {
  return s.stride_h == 1 && s.stride_w == 1 && s.Ci <= kDirectMaxChannels;
}

void conv2d_forward_direct(float* y, const float* x, const float* w, const float* b, const Conv2dShape& s) {
  conv2d_check(s);
  COMAC_CHECK(conv2d_direct_applicable(s), "conv2d direct: stride 1 and at most ", kDirectMaxChannels,
              " input channels, got ", s.str());
  const int64_t Ho = s.Ho(), Wo = s.Wo(), KK = s.Kh * s.Kw;
  if (s.N * s.Co * Ho * Wo == 0) return;
  const int64_t tiles_x = ceil_div(Wo, kP), blocks = ceil_div(s.Co, kCB);
  // Padded input: rows oy + ky in [0, Ho + Kh - 1), columns up to the last tile's reach.
  const int64_t Hp = Ho + s.Kh - 1, Wp = tiles_x * kP + s.Kw - 1, plane = Hp * Wp;
  Arena& arena = thread_arena();
  Arena::Scope scope(arena);
  float* xp = arena.alloc<float>(static_cast<size_t>(s.N * s.Ci * plane));
  std::fill(xp, xp + s.N * s.Ci * plane, 0.0f);
  for (int64_t nc = 0; nc < s.N * s.Ci; ++nc)
    for (int64_t Y = 0; Y < Hp; ++Y) {
      const int64_t iy = Y - s.pad_h;
      if (iy < 0 || iy >= s.H) continue;
      // padded column X holds input column X - pad_w
      const int64_t x0 = std::max<int64_t>(0, s.pad_w), x1 = std::min<int64_t>(Wp, s.W + s.pad_w);
      if (x1 > x0)
        std::memcpy(xp + nc * plane + Y * Wp + x0, x + (nc * s.H + iy) * s.W + (x0 - s.pad_w),
                    sizeof(float) * static_cast<size_t>(x1 - x0));
    }
  // Weights per block of kCB output channels: [(ci, ky, kx)][kCB], zero past Co; bias likewise.
  float* wt = arena.alloc<float>(static_cast<size_t>(blocks * s.Ci * KK * kCB));
  float* bb = arena.alloc<float>(static_cast<size_t>(blocks * kCB));
  for (int64_t blk = 0; blk < blocks; ++blk)
    for (int64_t c = 0; c < kCB; ++c) {
      const int64_t co = blk * kCB + c;
      bb[blk * kCB + c] = co < s.Co && b ? b[co] : 0.0f;
      for (int64_t t = 0; t < s.Ci * KK; ++t) wt[(blk * s.Ci * KK + t) * kCB + c] = co < s.Co ? w[co * s.Ci * KK + t] : 0.0f;
    }
  const int64_t rows = s.N * Ho;
#pragma omp parallel for num_threads(threads_for(rows * Wo * s.Co * s.Ci * KK, 1 << 20)) schedule(static)
  for (int64_t r = 0; r < rows; ++r) {
    const int64_t n = r / Ho, oy = r % Ho;
    for (int64_t blk = 0; blk < blocks; ++blk) {
      const int64_t cb = std::min<int64_t>(kCB, s.Co - blk * kCB);
      float* yr = y + ((n * s.Co + blk * kCB) * Ho + oy) * Wo;
      for (int64_t t = 0; t < tiles_x; ++t) {
        const int64_t ox0 = t * kP;
        tile(yr + ox0, Ho * Wo, cb, std::min<int64_t>(kP, Wo - ox0), xp + n * s.Ci * plane + oy * Wp + ox0, Wp, plane,
             wt + blk * s.Ci * KK * kCB, bb + blk * kCB, s.Ci, s.Kh, s.Kw);
      }
    }
  }
}

}  // namespace comac::kernels
