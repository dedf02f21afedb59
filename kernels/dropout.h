// Inverted dropout: each element is kept with probability 1 - p and scaled by 1 / (1 - p),
// so the expected output equals the input (p == 1 drops everything). The mask is drawn from a
// 64-bit seed (the op takes it from a comac::Rng). Chunk k = i / kDropoutChunk has four
// generators of its own, Rng(dropout_chunk_seed(seed, 4 k + s)), s = 0..3, so the mask is the
// same at any thread count and chunks are drawn in parallel. Element pair q of a chunk
// (elements 2q, 2q + 1) takes the next 64-bit draw of generator q % 4: the low 32 bits decide
// element 2q, the high ones 2q + 1; an element is dropped when its bits are < p * 2^32.
#pragma once
#include <cstdint>

namespace comac::kernels {

constexpr int64_t kDropoutChunk = 4096;

// mask [n] = 0 or 1 / (1 - p); y [n] = x * mask. 0 <= p <= 1.
void dropout_forward(float* y, float* mask, const float* x, int64_t n, float p, uint64_t seed);
// dx [n] += dy * mask.
void dropout_backward(float* dx, const float* dy, const float* mask, int64_t n);

// The seed of generator s of chunk k is dropout_chunk_seed(seed, 4 k + s).
uint64_t dropout_chunk_seed(uint64_t seed, int64_t chunk);

// Plain reference: one element after the other, switching generator at chunk boundaries.
void dropout_forward_reference(float* y, float* mask, const float* x, int64_t n, float p, uint64_t seed);

}  // namespace comac::kernels
