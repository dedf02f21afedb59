// CoordHashTable: an open-addressing hash table from 64-bit site keys to int32 indices.
//
// Linear probing over a power-of-two number of slots, kept at most half full, so a lookup
// that misses stops after a short run. Keys and values live in two arrays: a miss (most
// neighbour queries miss) reads only the 8-byte keys, and the whole key array of a frame fits
// in L2. Keys are compared whole, so two sites are never merged. The key ~0 marks an empty
// slot and cannot be stored (packed coordinates never produce it). The table grows by doubling
// when an insert would pass half load, up to 2^31 slots; beyond that it throws. Storage comes
// from the tensor pool and clear() keeps it, so a frame loop reuses one table without
// touching fresh pages.
#pragma once
#include <cstdint>

#include "tensor/tensor.h"

namespace comac::sparse {

class CoordHashTable {
 public:
  static constexpr uint64_t kEmpty = ~uint64_t{0};
  static constexpr int64_t kMaxCapacity = int64_t{1} << 31;
  static constexpr int64_t kBatch = 64;  // keys per round of find_batch

  explicit CoordHashTable(int64_t expected_keys = 0);

  // Empties the table, keeping its capacity.
  void clear();
  // Capacity for n keys at load <= 1/2 (rehashes the present keys when it grows).
  void reserve(int64_t n);
  // Inserts key -> value when the key is absent. Returns the slot holding the key; *inserted
  // (if given) says whether it was new. A later insert that grows the table moves slots.
  int64_t insert(uint64_t key, int32_t value, bool* inserted = nullptr);
  // The key's value, or -1 when absent.
  int32_t find(uint64_t key) const {
    uint64_t i = slot_of(key);
    const uint64_t* k = keys_.data();
    while (true) {
      const uint64_t s = k[i];
      if (s == kEmpty) return -1;  // tested first, so looking up ~0 itself finds nothing
      if (s == key) return vals_.data()[i];
      i = (i + 1) & mask_;
    }
  }
  // Looks up n keys at once into out[0..n) (-1 when absent). The first probes are issued
  // together with no branch on their outcome, so their cache misses overlap; only the few
  // keys whose home slot holds another key walk on.
  void find_batch(const uint64_t* keys, int32_t* out, int64_t n) const {
    for (; n > kBatch; n -= kBatch, keys += kBatch, out += kBatch) find_batch(keys, out, kBatch);
    constexpr int32_t kWalk = -2;
    const uint64_t* k = keys_.data();
    const int32_t* v = vals_.data();
    uint64_t slot[kBatch];
    for (int64_t i = 0; i < n; ++i) slot[i] = slot_of(keys[i]);
    for (int64_t i = 0; i < n; ++i) {
      const uint64_t s = k[slot[i]];
      const int32_t val = v[slot[i]];
      out[i] = s == keys[i] ? val : (s == kEmpty ? -1 : kWalk);
    }
    for (int64_t i = 0; i < n; ++i) {
      if (out[i] != kWalk) continue;
      uint64_t j = slot[i];
      while (true) {
        j = (j + 1) & mask_;
        if (k[j] == kEmpty) { out[i] = -1; break; }
        if (k[j] == keys[i]) { out[i] = v[j]; break; }
      }
    }
  }
  // The key's slot, or -1 when absent.
  int64_t find_slot(uint64_t key) const;
  int32_t& value_at(int64_t slot) { return vals_.data()[slot]; }
  int32_t value_at(int64_t slot) const { return vals_.data()[slot]; }
  uint64_t key_at(int64_t slot) const { return keys_.data()[slot]; }

  int64_t size() const { return size_; }
  int64_t capacity() const { return capacity_; }
  // Longest probe run of any present key (a test and benchmark statistic).
  int64_t max_probe() const;
  void swap(CoordHashTable& o) noexcept;

 private:
  // Fibonacci hashing: the golden-ratio multiply spreads keys that differ in any field.
  uint64_t slot_of(uint64_t key) const { return (key * 0x9E3779B97F4A7C15ull) >> shift_; }
  void rehash(int64_t new_capacity);
  BasicTensor<uint64_t> keys_;
  IntTensor vals_;
  int64_t size_ = 0, capacity_ = 0;
  uint64_t mask_ = 0;
  int shift_ = 64;
};

}  // namespace comac::sparse
