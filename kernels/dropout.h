// Inverted dropout: each element is kept with probability 1 - p and scaled by 1 / (1 - p),
// so the expected output equals the input (p == 1 drops everything). The mask is drawn from a
// 64-bit seed (the op takes it from a comac::Rng): element i of chunk k = i / kDropoutChunk
// uses its own generator Rng(chunk_seed(seed, k)), so the mask is the same at any thread
// count and chunks can be drawn in parallel.
#pragma once
#include <cstdint>

namespace comac::kernels {

constexpr int64_t kDropoutChunk = 4096;

// mask [n] = 0 or 1 / (1 - p); y [n] = x * mask. 0 <= p <= 1.
void dropout_forward(float* y, float* mask, const float* x, int64_t n, float p, uint64_t seed);
// dx [n] += dy * mask.
void dropout_backward(float* dx, const float* dy, const float* mask, int64_t n);

// The seed of chunk k's generator.
uint64_t dropout_chunk_seed(uint64_t seed, int64_t chunk);

// Plain reference: one element after the other, switching generator at chunk boundaries.
void dropout_forward_reference(float* y, float* mask, const float* x, int64_t n, float p, uint64_t seed);

}  // namespace comac::kernels
