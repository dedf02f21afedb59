#include "tensor/storage.h"

#include <cstdlib>
#include <new>

#include "tensor/error.h"

namespace comac {

namespace {
constexpr size_t kHeader = 64;  // the Storage header sits in front of the data, one cache line
constexpr size_t kMinBlock = 256;
// Small blocks (headers, scalars, per-class vectors) come in slabs of kSlab: how many are alive
// at once varies a little from frame to frame, and a slab absorbs those rare new high waters
// so that a long-running loop stops taking memory from the system after its first frames.
constexpr size_t kSmallMax = 4096;
constexpr size_t kSlab = 32;
}  // namespace

StoragePool& StoragePool::global() {
  // Leaked on purpose: storages may be released during static destruction.
  static StoragePool* pool = new StoragePool();
  return *pool;
}

// Four size classes per power of two: at most 25% slack, and a block freed by one frame
// fits the same request in the next.
size_t StoragePool::size_class(size_t bytes) {
  if (bytes <= kMinBlock) return kMinBlock;
  int lg = 63 - __builtin_clzll(bytes - 1);  // 2^lg < bytes <= 2^(lg+1)
  size_t quarter = size_t{1} << (lg - 2);
  size_t base = size_t{1} << lg;
  size_t steps = (bytes - base + quarter - 1) / quarter;  // 1..4
  return base + steps * quarter;
}

size_t StoragePool::class_capacity(int i) {
  return i == 0 ? kMinBlock : (size_t{1} << (8 + (i - 1) / 4)) + ((i - 1) % 4 + 1) * (size_t{1} << (6 + (i - 1) / 4));
}

int StoragePool::class_index(size_t capacity) {
  if (capacity <= kMinBlock) return 0;
  int lg = 63 - __builtin_clzll(capacity - 1);
  size_t quarter = size_t{1} << (lg - 2);
  size_t base = size_t{1} << lg;
  int steps = static_cast<int>((capacity - base + quarter - 1) / quarter);
  int idx = (lg - 8) * 4 + steps;
  return idx < kClasses ? idx : -1;
}

void* StoragePool::allocate(size_t bytes, size_t* capacity) {
  size_t cap = size_class(bytes);
  int idx = class_index(cap);
  {
    std::lock_guard<std::mutex> lock(mu_);
    int from = idx >= 0 && free_[idx] ? idx : -1;
    // An empty large class borrows from the next kLendClasses classes up, but only a block that
    // class did not need all through the last frame (its surplus, see end_frame()): a frame
    // with fewer or smaller tensors than the ones before takes no memory from the system, and
    // a class never lends what its own requests take each frame.
    if (from < 0 && idx >= 0 && cap > kSmallMax)
      for (int b = idx + 1; b < kClasses && b <= idx + kLendClasses; ++b)
        if (free_[b] && lendable_[b] > 0) {
          from = b;
          lendable_[b]--;
          st_.lent++;
          break;
        }
    if (from >= 0) {
      void* block = free_[from];
      free_[from] = *static_cast<void**>(block);
      const size_t got = class_capacity(from);
      if (--free_count_[from] < low_[from]) low_[from] = free_count_[from];
      st_.bytes_cached -= got;
      st_.bytes_in_use += got;
      if (st_.bytes_in_use > st_.peak_in_use) st_.peak_in_use = st_.bytes_in_use;
      st_.reuses++;
      *capacity = got;
      return block;
    }
  }
  if (cap <= kSmallMax && idx >= 0) {
    char* slab = static_cast<char*>(std::aligned_alloc(64, cap * kSlab));
    if (!slab) throw Error(str("StoragePool: out of memory allocating ", cap * kSlab, " bytes"));
    std::lock_guard<std::mutex> lock(mu_);
    for (size_t i = 1; i < kSlab; ++i) {  // slab blocks are never freed (trim keeps them)
      void* b = slab + i * cap;
      *static_cast<void**>(b) = free_[idx];
      free_[idx] = b;
    }
    free_count_[idx] += static_cast<int64_t>(kSlab - 1);
    st_.bytes_cached += cap * (kSlab - 1);
    st_.bytes_in_use += cap;
    st_.os_allocations++;
    size_t held = st_.bytes_in_use + st_.bytes_cached;
    if (held > st_.peak_bytes) st_.peak_bytes = held;
    *capacity = cap;
    return slab;
  }
  void* block = std::aligned_alloc(64, cap);
  if (!block) throw Error(str("StoragePool: out of memory allocating ", cap, " bytes"));
  std::lock_guard<std::mutex> lock(mu_);
  st_.bytes_in_use += cap;
  st_.os_allocations++;
  size_t held = st_.bytes_in_use + st_.bytes_cached;
  if (held > st_.peak_bytes) st_.peak_bytes = held;
  if (st_.bytes_in_use > st_.peak_in_use) st_.peak_in_use = st_.bytes_in_use;
  *capacity = cap;
  return block;
}

void StoragePool::release(void* block, size_t capacity) {
  int idx = class_index(capacity);
  std::lock_guard<std::mutex> lock(mu_);
  st_.bytes_in_use -= capacity;
  if (idx < 0) {  // beyond the largest class: straight back to the system
    std::free(block);
    return;
  }
  *static_cast<void**>(block) = free_[idx];
  free_[idx] = block;
  free_count_[idx]++;
  st_.bytes_cached += capacity;
}

void StoragePool::end_frame() {
  std::lock_guard<std::mutex> lock(mu_);
  for (int i = 0; i < kClasses; ++i) {
    lendable_[i] = low_[i];
    low_[i] = free_count_[i];
  }
}

PoolStats StoragePool::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return st_;
}

void StoragePool::trim() {
  std::lock_guard<std::mutex> lock(mu_);
  for (int i = class_index(kSmallMax) + 1; i < kClasses; ++i) {  // small classes live in slabs
    while (free_[i]) {
      void* next = *static_cast<void**>(free_[i]);
      std::free(free_[i]);
      free_[i] = next;
    }
    free_count_[i] = low_[i] = lendable_[i] = 0;
  }
  st_.bytes_cached = 0;
  for (int i = 0; i <= class_index(kSmallMax); ++i)
    for (void* b = free_[i]; b; b = *static_cast<void**>(b)) st_.bytes_cached += class_capacity(i);
}

void StoragePool::reset_peak() {
  std::lock_guard<std::mutex> lock(mu_);
  st_.peak_bytes = st_.bytes_in_use + st_.bytes_cached;
  st_.peak_in_use = st_.bytes_in_use;
}

Storage* Storage::create(size_t bytes) {
  size_t cap = 0;
  void* block = StoragePool::global().allocate(bytes + kHeader, &cap);
  Storage* s = new (block) Storage();
  s->owned_ = true;
  s->bytes_ = bytes;
  s->capacity_ = cap;
  s->data_ = static_cast<char*>(block) + kHeader;
  return s;
}

Storage* Storage::wrap(void* data, size_t bytes) {
  size_t cap = 0;
  void* block = StoragePool::global().allocate(kHeader, &cap);
  Storage* s = new (block) Storage();
  s->owned_ = false;
  s->bytes_ = bytes;
  s->capacity_ = cap;
  s->data_ = data;
  return s;
}

void Storage::release() {
  if (refs_.fetch_sub(1, std::memory_order_acq_rel) != 1) return;
  size_t cap = capacity_;
  this->~Storage();
  StoragePool::global().release(this, cap);
}

}  // namespace comac
