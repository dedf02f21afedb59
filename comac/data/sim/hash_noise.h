// Counter-based randomness for the sensors: every noise value is a pure function of
// (seed, frame, ray or pixel index, purpose), never of thread order, so a frame is the same
// bytes whatever the thread count. Also value noise for procedural textures.
#pragma once
#include <cstdint>

#include "comac/data/sim/vec.h"

namespace comac::data::sim {

inline uint64_t mix64(uint64_t z) {
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}
inline uint64_t hash3(uint64_t a, uint64_t b, uint64_t c) { return mix64(a ^ mix64(b ^ mix64(c))); }
// Uniform in [0, 1) from 24 bits of h (bits `shift`..`shift`+23).
inline float u01(uint64_t h, int shift = 40) { return static_cast<float>((h >> shift) & 0xFFFFFF) * (1.0f / 16777216.0f); }
// Approximately standard normal from one hash (Irwin-Hall with 4 uniforms of 16 bits; |x| <= 3.46).
inline float approx_normal(uint64_t h) {
  float s = 0;
  for (int i = 0; i < 4; ++i) s += static_cast<float>((h >> (16 * i)) & 0xFFFF) * (1.0f / 65536.0f);
  return (s - 2.0f) * 1.7320508f;
}

// Purposes (the `c` of hash3), so that independent draws for one ray never collide.
enum NoiseSalt : uint64_t {
  kSaltRange = 1, kSaltIntensity, kSaltDrop, kSaltEarly, kSaltRainPoint, kSaltAzimuth,
  kSaltPixel, kSaltStreaks, kSaltGain,
};

// Value noise on the integer lattice, smooth in between, in [0, 1).
inline float lattice(int32_t x, int32_t y, uint32_t seed) {
  uint64_t h = mix64((static_cast<uint64_t>(static_cast<uint32_t>(x)) << 32 | static_cast<uint32_t>(y)) ^
                     (static_cast<uint64_t>(seed) * 0x632be59bd9b4e019ull));
  return u01(h);
}
inline float value_noise2(float x, float y, uint32_t seed) {
  float fx = std::floor(x), fy = std::floor(y);
  int32_t ix = static_cast<int32_t>(fx), iy = static_cast<int32_t>(fy);
  float tx = x - fx, ty = y - fy;
  tx = tx * tx * (3 - 2 * tx);
  ty = ty * ty * (3 - 2 * ty);
  float a = lattice(ix, iy, seed), b = lattice(ix + 1, iy, seed);
  float c = lattice(ix, iy + 1, seed), d = lattice(ix + 1, iy + 1, seed);
  return (a + (b - a) * tx) + ((c + (d - c) * tx) - (a + (b - a) * tx)) * ty;
}
// Two octaves, in [0, 1).
inline float fbm2(float x, float y, uint32_t seed) {
  return 0.65f * value_noise2(x, y, seed) + 0.35f * value_noise2(2.03f * x + 17.1f, 2.03f * y - 5.3f, seed + 1);
}
// A per-cell random value (no interpolation), e.g. one per window or per tile.
inline float cell_value(float x, float y, uint32_t seed) {
  return lattice(static_cast<int32_t>(std::floor(x)), static_cast<int32_t>(std::floor(y)), seed);
}

}  // namespace comac::data::sim
