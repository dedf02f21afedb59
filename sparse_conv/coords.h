// Site coordinates (batch, x, y, z) packed exactly into one 64-bit key.
//
// Layout, bit 63 down to 0:   0 | batch (9 bits) | x + 2^17 (18) | y + 2^17 (18) | z + 2^17 (18)
// Each coordinate is biased into [0, 2^18), so the numeric order of keys is the lexicographic
// order of (batch, x, y, z): sorting keys sorts sites, and a neighbour at offset (dx, dy, dz)
// of an interior site is key + dx*2^36 + dy*2^18 + dz. Bit 63 is always 0. Packing a value
// outside the limits is a comac::Error:
// a coordinate is never wrapped into a neighbouring field.
#pragma once
#include <cstdint>

#include "tensor/tensor.h"

namespace comac::sparse {

inline constexpr int kCoordBits = 18;
inline constexpr int kBatchBits = 9;
inline constexpr int32_t kCoordMin = -(1 << (kCoordBits - 1));     // -131072
inline constexpr int32_t kCoordMax = (1 << (kCoordBits - 1)) - 1;  //  131071
inline constexpr int32_t kBatchMax = (1 << kBatchBits) - 1;        //  511
inline constexpr int kShiftZ = 0, kShiftY = kCoordBits, kShiftX = 2 * kCoordBits, kShiftB = 3 * kCoordBits;
inline constexpr uint64_t kCoordMask = (uint64_t{1} << kCoordBits) - 1;
inline constexpr uint64_t kBias = uint64_t{1} << (kCoordBits - 1);

// Sorted site keys of one level: a tensor of uint64 (unique, ascending).
using KeyTensor = BasicTensor<uint64_t>;

struct Coord {
  int32_t b = 0, x = 0, y = 0, z = 0;
  bool operator==(const Coord&) const = default;
};

inline constexpr bool coord_in_range(int64_t v) { return v >= kCoordMin && v <= kCoordMax; }

// No range check: callers guarantee every field is within the limits.
inline constexpr uint64_t pack_key_unchecked(int32_t b, int32_t x, int32_t y, int32_t z) {
  return (static_cast<uint64_t>(b) << kShiftB) | ((static_cast<uint64_t>(x + static_cast<int64_t>(kBias))) << kShiftX) |
         ((static_cast<uint64_t>(y + static_cast<int64_t>(kBias))) << kShiftY) |
         (static_cast<uint64_t>(z + static_cast<int64_t>(kBias)));
}

// Throws a comac::Error naming the coordinate when a field is outside the packing limits.
uint64_t pack_key(int64_t b, int64_t x, int64_t y, int64_t z);

inline constexpr Coord unpack_key(uint64_t k) {
  return {static_cast<int32_t>(k >> kShiftB),
          static_cast<int32_t>(static_cast<int64_t>((k >> kShiftX) & kCoordMask) - static_cast<int64_t>(kBias)),
          static_cast<int32_t>(static_cast<int64_t>((k >> kShiftY) & kCoordMask) - static_cast<int64_t>(kBias)),
          static_cast<int32_t>(static_cast<int64_t>(k & kCoordMask) - static_cast<int64_t>(kBias))};
}

// The signed key difference of an offset (valid between two sites that are both in range).
inline constexpr int64_t key_delta(int dx, int dy, int dz) {
  return static_cast<int64_t>(dx) * (int64_t{1} << kShiftX) + static_cast<int64_t>(dy) * (int64_t{1} << kShiftY) + dz;
}

// Offsets of the 3x3x3 submanifold kernel: index k = (dx+1)*9 + (dy+1)*3 + (dz+1), the last
// coordinate fastest (SparseConvNet's filter order). The centre is 13; k and 26-k are mirrors.
inline constexpr int kSubmVolume = 27, kSubmCentre = 13, kSubmHalf = 13;
inline constexpr int subm_dx(int k) { return k / 9 - 1; }
inline constexpr int subm_dy(int k) { return (k / 3) % 3 - 1; }
inline constexpr int subm_dz(int k) { return k % 3 - 1; }

// Offsets of the kernel-2 stride-2 convolution: child = 2 * parent + (ox, oy, oz), index
// o = ox*4 + oy*2 + oz (again SparseConvNet's order).
inline constexpr int kDownVolume = 8;

// Throws unless keys[0..n) are strictly ascending (unique sorted sites); `what` names the caller.
void check_sorted_unique(const uint64_t* keys, int64_t n, const char* what);

}  // namespace comac::sparse
