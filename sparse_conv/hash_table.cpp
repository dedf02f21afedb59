#include "sparse_conv/hash_table.h"

#include <algorithm>
#include <utility>

namespace comac::sparse {

namespace {
int64_t capacity_for(int64_t n) {
  int64_t cap = 16;
  while (cap < 2 * n) cap *= 2;
  return cap;
}
}  // namespace

CoordHashTable::CoordHashTable(int64_t expected_keys) { rehash(capacity_for(expected_keys)); }

void CoordHashTable::clear() {
  uint64_t* k = keys_.data();
  std::fill(k, k + capacity_, kEmpty);
  size_ = 0;
}

void CoordHashTable::reserve(int64_t n) {
  COMAC_CHECK(n >= 0, "CoordHashTable::reserve: negative count ", n);
  COMAC_CHECK(2 * n <= kMaxCapacity, "CoordHashTable: ", n, " keys exceed the table limit of ", kMaxCapacity / 2,
              " (load 1/2 of 2^31 slots)");
  if (capacity_for(n) > capacity_) rehash(capacity_for(n));
}

void CoordHashTable::rehash(int64_t new_capacity) {
  BasicTensor<uint64_t> old_keys = std::move(keys_);
  IntTensor old_vals = std::move(vals_);
  const int64_t old_capacity = capacity_;
  keys_ = BasicTensor<uint64_t>::full({new_capacity}, kEmpty);
  vals_ = IntTensor::empty({new_capacity});
  capacity_ = new_capacity;
  mask_ = static_cast<uint64_t>(new_capacity - 1);
  shift_ = 64 - __builtin_ctzll(static_cast<uint64_t>(new_capacity));
  for (int64_t s = 0; s < old_capacity; ++s) {
    const uint64_t key = old_keys[s];
    if (key == kEmpty) continue;
    uint64_t i = slot_of(key);
    while (keys_[i] != kEmpty) i = (i + 1) & mask_;
    keys_[i] = key;
    vals_[i] = old_vals[s];
  }
}

int64_t CoordHashTable::insert(uint64_t key, int32_t value, bool* inserted) {
  COMAC_CHECK(key != kEmpty, "CoordHashTable::insert: the key ~0 is reserved for empty slots");
  if (2 * (size_ + 1) > capacity_) {
    COMAC_CHECK(capacity_ * 2 <= kMaxCapacity, "CoordHashTable: inserting key ", size_ + 1,
                " would pass load 1/2 of the largest table (", kMaxCapacity, " slots)");
    rehash(capacity_ * 2);
  }
  uint64_t i = slot_of(key);
  uint64_t* k = keys_.data();
  while (true) {
    if (k[i] == key) {
      if (inserted) *inserted = false;
      return static_cast<int64_t>(i);
    }
    if (k[i] == kEmpty) break;
    i = (i + 1) & mask_;
  }
  k[i] = key;
  vals_[static_cast<int64_t>(i)] = value;
  size_++;
  if (inserted) *inserted = true;
  return static_cast<int64_t>(i);
}

int64_t CoordHashTable::find_slot(uint64_t key) const {
  uint64_t i = slot_of(key);
  const uint64_t* k = keys_.data();
  while (true) {
    if (k[i] == kEmpty) return -1;
    if (k[i] == key) return static_cast<int64_t>(i);
    i = (i + 1) & mask_;
  }
}

int64_t CoordHashTable::max_probe() const {
  int64_t worst = 0;
  for (int64_t s = 0; s < capacity_; ++s) {
    const uint64_t key = keys_[s];
    if (key == kEmpty) continue;
    const int64_t home = static_cast<int64_t>(slot_of(key));
    worst = std::max(worst, ((s - home) & static_cast<int64_t>(mask_)) + 1);
  }
  return worst;
}

void CoordHashTable::swap(CoordHashTable& o) noexcept {
  std::swap(keys_, o.keys_);
  std::swap(vals_, o.vals_);
  std::swap(size_, o.size_);
  std::swap(capacity_, o.capacity_);
  std::swap(mask_, o.mask_);
  std::swap(shift_, o.shift_);
}

}  // namespace comac::sparse
