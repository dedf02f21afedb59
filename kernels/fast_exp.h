// exp for float lanes, written so the compiler vectorises it (no libm call, no branches):
// x = n ln2 + r with |r| <= ln2/2 (Cody-Waite split of ln2), e^r by a degree-6 polynomial,
// 2^n by building the exponent bits. Max relative error ~2e-7 (about 2 ulp) on
// [-87, 88]; below -87 the result flushes to 0 (the smallest normal is e^-87.3), above 88
// it is +Inf, and NaN stays NaN. Used where a kernel takes millions of exps per frame
// (softmax over queue similarities); std::exp is not vectorised without -ffast-math.
#pragma once
#include <cstdint>
#include <cstring>

namespace comac::kernels {

inline float fast_exp(float x) {
  const float kLog2e = 1.44269504088896341f;
  const float kLn2Hi = 0.693145751953125f, kLn2Lo = 1.428606765330187045e-06f;
  float xc = x < -87.0f ? -87.0f : (x > 88.0f ? 88.0f : x);
  // Round to nearest by the 1.5 * 2^23 trick (a floor call would stop the vectoriser).
  float n = (xc * kLog2e + 12582912.0f) - 12582912.0f;
  float r = xc - n * kLn2Hi - n * kLn2Lo;
  // e^r, Taylor/minimax degree 6 on [-0.347, 0.347]
  float p = 1.0f / 720.0f;
  p = p * r + 1.0f / 120.0f;
  p = p * r + 1.0f / 24.0f;
  p = p * r + 1.0f / 6.0f;
  p = p * r + 0.5f;
  p = p * r + 1.0f;
  p = p * r + 1.0f;
  int32_t bits = (static_cast<int32_t>(n) + 127) << 23;
  float scale;
  std::memcpy(&scale, &bits, sizeof(scale));
  float y = p * scale;
  y = x < -87.0f ? 0.0f : y;
  y = x > 88.0f ? __builtin_inff() : y;
  return x != x ? x : y;
}

// x[j] <- exp(x[j] - shift) in place; returns the sum. The map and the sum are separate
// plain loops (both vectorise); the sum keeps sixteen partials added in a fixed order, so the
// loop vectorises without -ffast-math reassociation and the result is deterministic.
inline double exp_shift_sum(float* __restrict x, int64_t n, float shift) {
  for (int64_t j = 0; j < n; ++j) x[j] = fast_exp(x[j] - shift);
  float part[16] = {};
  int64_t j = 0;
  for (; j + 16 <= n; j += 16)
    for (int l = 0; l < 16; ++l) part[l] += x[j + l];
  double s = 0.0;
  for (; j < n; ++j) s += x[j];
  for (int l = 0; l < 16; ++l) s += part[l];
  return s;
}

}  // namespace comac::kernels
