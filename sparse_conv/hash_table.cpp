#include "sparse_conv/hash_table.h"

#include <algorithm>
#include <cstring>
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
  std::memset(tags_.data(), 0, static_cast<size_t>(capacity_));
  size_ = 0;
}

void CoordHashTable::reserve(int64_t n) {
  COMAC_CHECK(n >= 0, "CoordHashTable::reserve: negative count ", n);
  COMAC_CHECK(2 * n <= kMaxCapacity, "CoordHashTable: ", n, " keys exceed the table limit of ", kMaxCapacity / 2,
              " (load 1/2 of 2^31 slots)");
  if (capacity_for(n) > capacity_) rehash(capacity_for(n));
}

void CoordHashTable::rehash(int64_t new_capacity) {
  BasicTensor<uint8_t> old_tags = std::move(tags_);
  BasicTensor<uint64_t> old_keys = std::move(keys_);
  IntTensor old_vals = std::move(vals_);
  const int64_t old_capacity = capacity_;
  tags_ = BasicTensor<uint8_t>::zeros({new_capacity});
  keys_ = BasicTensor<uint64_t>::empty({new_capacity});
  vals_ = IntTensor::empty({new_capacity});
  capacity_ = new_capacity;
  mask_ = static_cast<uint64_t>(new_capacity - 1);
  shift_ = 64 - __builtin_ctzll(static_cast<uint64_t>(new_capacity));
  for (int64_t s = 0; s < old_capacity; ++s) {
    if (old_tags[s] == 0) continue;
    const uint64_t key = old_keys[s], h = hash(key);
    uint64_t i = h >> shift_;
    while (tags_[static_cast<int64_t>(i)] != 0) i = (i + 1) & mask_;
    tags_[static_cast<int64_t>(i)] = tag_of(h);
    keys_[static_cast<int64_t>(i)] = key;
    vals_[static_cast<int64_t>(i)] = old_vals[s];
  }
}

int64_t CoordHashTable::insert(uint64_t key, int32_t value, bool* inserted) {
  if (2 * (size_ + 1) > capacity_) {
    COMAC_CHECK(capacity_ * 2 <= kMaxCapacity, "CoordHashTable: inserting key ", size_ + 1,
                " would pass load 1/2 of the largest table (", kMaxCapacity, " slots)");
    rehash(capacity_ * 2);
  }
  const uint64_t h = hash(key);
  const uint8_t t = tag_of(h);
  uint8_t* tags = tags_.data();
  uint64_t i = h >> shift_;
  for (; tags[i] != 0; i = (i + 1) & mask_) {
    if (tags[i] == t && keys_.data()[i] == key) {
      if (inserted) *inserted = false;
      return static_cast<int64_t>(i);
    }
  }
  tags[i] = t;
  keys_.data()[i] = key;
  vals_.data()[i] = value;
  size_++;
  if (inserted) *inserted = true;
  return static_cast<int64_t>(i);
}

int64_t CoordHashTable::max_probe() const {
  int64_t worst = 0;
  for (int64_t s = 0; s < capacity_; ++s) {
    if (tags_[s] == 0) continue;
    const int64_t home = static_cast<int64_t>(hash(keys_[s]) >> shift_);
    worst = std::max(worst, ((s - home) & static_cast<int64_t>(mask_)) + 1);
  }
  return worst;
}

void CoordHashTable::swap(CoordHashTable& o) noexcept {
  std::swap(tags_, o.tags_);
  std::swap(keys_, o.keys_);
  std::swap(vals_, o.vals_);
  std::swap(size_, o.size_);
  std::swap(capacity_, o.capacity_);
  std::swap(mask_, o.mask_);
  std::swap(shift_, o.shift_);
}

}  // namespace comac::sparse
