// CoordHashTable: an open-addressing hash table from 64-bit site keys to int32 indices.
//
// Linear probing over a power-of-two number of slots, kept at most half full. Each slot has a
// one-byte tag (0: empty, else 0x80 | 7 more bits of the key's hash) in its own array, beside
// the keys and the values: a lookup walks the tags, which for a frame's table (64 KiB for
// 20,000 sites) stay in L1, and reads a key only when its tag matches (1 in 128 for another
// key). Most neighbour queries miss, and a miss usually ends at an empty tag without touching
// a key. Keys are compared whole, so two sites are never merged; every 64-bit value is a valid
// key. The table grows by doubling when an insert would pass half load, up to 2^31 slots;
// beyond that it throws. Storage comes from the tensor pool and clear() keeps it, so a frame
// loop reuses one table without touching fresh pages.
#pragma once
#include <cstdint>

#include "tensor/tensor.h"

namespace comac::sparse {

class CoordHashTable {
 public:
  static constexpr int64_t kMaxCapacity = int64_t{1} << 31;
  static constexpr int64_t kBatch = 64;  // keys per round of find_batch

  explicit CoordHashTable(int64_t expected_keys = 0);
  // Tensors are shared handles: a copy would alias the slots, so a table only moves.
  CoordHashTable(const CoordHashTable&) = delete;
  CoordHashTable& operator=(const CoordHashTable&) = delete;
  CoordHashTable(CoordHashTable&&) = default;
  CoordHashTable& operator=(CoordHashTable&&) = default;

  // Empties the table, keeping its capacity.
  void clear();
  // Capacity for n keys at load <= 1/2 (rehashes the present keys when it grows).
  void reserve(int64_t n);
  // Inserts key -> value when the key is absent. Returns the slot holding the key; *inserted
  // (if given) says whether it was new. A later insert that grows the table moves slots.
  int64_t insert(uint64_t key, int32_t value, bool* inserted = nullptr);
  // The key's value, or -1 when absent.
  int32_t find(uint64_t key) const {
    const int64_t s = find_slot(key);
    return s < 0 ? -1 : vals_.data()[s];
  }
  // The key's slot, or -1 when absent.
  int64_t find_slot(uint64_t key) const {
    const uint64_t h = hash(key);
    const uint8_t t = tag_of(h);
    const uint8_t* tags = tags_.data();
    const uint64_t* k = keys_.data();
    for (uint64_t i = h >> shift_;; i = (i + 1) & mask_) {
      if (tags[i] == 0) return -1;
      if (tags[i] == t && k[i] == key) return static_cast<int64_t>(i);
    }
  }
  // Looks up n keys into out[0..n) (-1 when absent). The home tags of a batch are read
  // together with no branch on their outcome, so their cache misses overlap; only keys whose
  // home slot is taken (by them or another key) walk on.
  void find_batch(const uint64_t* keys, int32_t* out, int64_t n) const {
    for (; n > kBatch; n -= kBatch, keys += kBatch, out += kBatch) find_batch(keys, out, kBatch);
    const uint8_t* tags = tags_.data();
    uint8_t home[kBatch];
    for (int64_t i = 0; i < n; ++i) home[i] = tags[hash(keys[i]) >> shift_];
    for (int64_t i = 0; i < n; ++i) out[i] = home[i] == 0 ? -1 : find(keys[i]);
  }
  int32_t& value_at(int64_t slot) { return vals_.data()[slot]; }
  int32_t value_at(int64_t slot) const { return vals_.data()[slot]; }
  uint64_t key_at(int64_t slot) const { return keys_.data()[slot]; }

  int64_t size() const { return size_; }
  int64_t capacity() const { return capacity_; }
  // Longest probe run of any present key (a test and benchmark statistic).
  int64_t max_probe() const;
  void swap(CoordHashTable& o) noexcept;

 private:
  // Fibonacci hashing: the golden-ratio multiply spreads keys that differ in any field; the
  // slot is the top bits of the product, the tag the 7 bits below them.
  static uint64_t hash(uint64_t key) { return key * 0x9E3779B97F4A7C15ull; }
  uint8_t tag_of(uint64_t h) const { return static_cast<uint8_t>(0x80 | ((h >> (shift_ - 7)) & 0x7f)); }
  void rehash(int64_t new_capacity);
  BasicTensor<uint8_t> tags_;
  BasicTensor<uint64_t> keys_;
  IntTensor vals_;
  int64_t size_ = 0, capacity_ = 0;
  uint64_t mask_ = 0;
  int shift_ = 64;
};

}  // namespace comac::sparse
