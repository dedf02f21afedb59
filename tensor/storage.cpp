#include "tensor/storage.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <new>

#include "tensor/error.h"

// AddressSanitizer cannot see blocks cut from a chunk, so the pool tells it: free blocks are
// poisoned (use after release is caught) and every block carries a poisoned redzone after
// what was asked for (an overflow is caught before it reaches the next block's tag).
#if defined(__SANITIZE_ADDRESS__)
#define COMAC_POOL_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define COMAC_POOL_ASAN 1
#endif
#endif
#ifdef COMAC_POOL_ASAN
#include <sanitizer/asan_interface.h>
#define POOL_POISON(p, n) ASAN_POISON_MEMORY_REGION((p), (n))
#define POOL_UNPOISON(p, n) ASAN_UNPOISON_MEMORY_REGION((p), (n))
#else
#define POOL_POISON(p, n) ((void)(p), (void)(n))
#define POOL_UNPOISON(p, n) ((void)(p), (void)(n))
#endif

namespace comac {

namespace {
constexpr size_t kHeader = 64;  // the Storage header sits in front of the data, one cache line
constexpr size_t kAlign = 64;
constexpr size_t kMinBlock = 256;
// Small blocks come in slabs of kSlab: how many are alive at once varies a little from frame
// to frame, and a slab absorbs those rare new high waters. Small stops at 1 KiB: a tensor that
// scales with a frame's points or voxels is larger than that in any real frame, and such a
// tensor moving to another size class in a larger frame is the case size classes handle badly.
constexpr size_t kSmallMax = 1024;
constexpr size_t kSlab = 32;
// Large blocks are cut from chunks of at least kChunk. Chunks are touched whole when taken:
// a page first touched in a later frame would make the resident size grow then.
constexpr size_t kChunk = size_t{16} << 20;
constexpr size_t kMinSplit = 1024;           // a smaller remainder stays with the block it follows
#ifdef COMAC_POOL_ASAN
constexpr size_t kRedzone = 64;
#else
constexpr size_t kRedzone = 0;
#endif

size_t round_up(size_t n, size_t a) { return (n + a - 1) / a * a; }
}  // namespace

// The 64-byte tag in front of every large block. Blocks of a chunk tile it; a sentinel tag
// (never free) closes it, so the physical neighbours of any block are found from its tag.
struct alignas(64) StoragePool::Block {
  size_t size;        // bytes of the block, tag included (a multiple of 64)
  size_t prev_size;   // the physically preceding block's size; 0: first in its chunk
  bool free;
  Block* next_free;   // address-ordered free list (free blocks only)
  Block* prev_free;
  Block* next() { return reinterpret_cast<Block*>(reinterpret_cast<char*>(this) + size); }
  Block* prev() { return prev_size ? reinterpret_cast<Block*>(reinterpret_cast<char*>(this) - prev_size) : nullptr; }
  char* payload() { return reinterpret_cast<char*>(this) + sizeof(Block); }
};

struct alignas(64) StoragePool::Chunk {
  Chunk* next;
  size_t bytes;  // the whole chunk: this header, its blocks and the sentinel
  StoragePool::Block* first() { return reinterpret_cast<StoragePool::Block*>(reinterpret_cast<char*>(this) + sizeof(Chunk)); }
};

StoragePool& StoragePool::global() {
  // Leaked on purpose: storages may be released during static destruction.
  static StoragePool* pool = new StoragePool();
  return *pool;
}

namespace {
thread_local StoragePool* t_current = nullptr;  // null: global()
}

StoragePool& StoragePool::current() { return t_current ? *t_current : global(); }

ScopedStoragePool::ScopedStoragePool(StoragePool& pool) : previous_(t_current) { t_current = &pool; }
ScopedStoragePool::~ScopedStoragePool() { t_current = previous_; }

StoragePool::~StoragePool() {
  for (Chunk* c = chunks_; c;) {
    Chunk* next = c->next;
    POOL_UNPOISON(c, c->bytes);
    std::free(c);
    c = next;
  }
  for (void* s = slabs_; s;) {
    void* next = *static_cast<void**>(s);
    std::free(s);
    s = next;
  }
}

// Small: four classes per power of two from 256 to 1024 (at most 25% slack). Large: rounded
// to 64 (a block may get up to kMinSplit more when the rest of a free block is too small).
size_t StoragePool::size_class(size_t bytes) {
  if (bytes <= kMinBlock) return kMinBlock;
  if (bytes > kSmallMax) return round_up(bytes, kAlign);
  int lg = 63 - __builtin_clzll(bytes - 1);  // 2^lg < bytes <= 2^(lg+1)
  size_t quarter = size_t{1} << (lg - 2);
  size_t base = size_t{1} << lg;
  size_t steps = (bytes - base + quarter - 1) / quarter;  // 1..4
  return base + steps * quarter;
}

size_t StoragePool::small_capacity(int i) {
  return i == 0 ? kMinBlock : (size_t{1} << (8 + (i - 1) / 4)) + ((i - 1) % 4 + 1) * (size_t{1} << (6 + (i - 1) / 4));
}

int StoragePool::small_class(size_t capacity) {
  if (capacity <= kMinBlock) return 0;
  int lg = 63 - __builtin_clzll(capacity - 1);
  size_t quarter = size_t{1} << (lg - 2);
  size_t base = size_t{1} << lg;
  int steps = static_cast<int>((capacity - base + quarter - 1) / quarter);
  return (lg - 8) * 4 + steps;
}

void StoragePool::count_in_use(size_t bytes) {
  st_.bytes_in_use += bytes;
  st_.bytes_cached -= bytes;
  st_.peak_in_use = std::max(st_.peak_in_use, st_.bytes_in_use);
}

// A slab: a link to the previous slab in its first line, then kSlab blocks of class idx.
void StoragePool::add_slab(int idx) {
  const size_t cap = small_capacity(idx);
  char* slab = static_cast<char*>(std::aligned_alloc(kAlign, kAlign + cap * kSlab));
  if (!slab) throw Error(str("StoragePool: out of memory allocating ", kAlign + cap * kSlab, " bytes"));
  *reinterpret_cast<void**>(slab) = slabs_;
  slabs_ = slab;
  for (size_t i = 0; i < kSlab; ++i) {
    void* b = slab + kAlign + i * cap;
    *static_cast<void**>(b) = small_free_[idx];
    small_free_[idx] = b;
  }
  small_[idx].total += static_cast<int64_t>(kSlab);
  st_.bytes_cached += cap * kSlab;
  st_.bytes_held += cap * kSlab;
  st_.peak_bytes = std::max(st_.peak_bytes, st_.bytes_held);
  st_.os_allocations++;
  st_.slabs++;
}

void* StoragePool::allocate(size_t bytes, size_t* capacity) {
  const size_t cap = size_class(bytes);
  if (cap > kSmallMax) return allocate_large(bytes, capacity);
  const int idx = small_class(cap);
  std::lock_guard<std::mutex> lock(mu_);
  if (small_free_[idx])
    st_.reuses++;
  else
    add_slab(idx);
  void* block = small_free_[idx];
  small_free_[idx] = *static_cast<void**>(block);
  SmallClass& c = small_[idx];
  c.frame_peak = std::max(c.frame_peak, ++c.live);
  count_in_use(cap);
  *capacity = cap;
  return block;
}

void StoragePool::release(void* block, size_t capacity) {
  if (capacity > kSmallMax) return release_large(block);
  const int idx = small_class(capacity);
  std::lock_guard<std::mutex> lock(mu_);
  st_.bytes_in_use -= small_capacity(idx);
  st_.bytes_cached += small_capacity(idx);
  small_[idx].live--;
  *static_cast<void**>(block) = small_free_[idx];
  small_free_[idx] = block;
}

// The free list is kept in address order, so first fit takes the lowest block that fits:
// frames reuse the same low memory and the high end of the pool stays untouched.
void StoragePool::link_free(Block* b) {
  Block* prev = nullptr;
  Block* next = free_head_;
  while (next && next < b) {
    prev = next;
    next = next->next_free;
  }
  b->prev_free = prev;
  b->next_free = next;
  (prev ? prev->next_free : free_head_) = b;
  if (next) next->prev_free = b;
}

void StoragePool::unlink_free(Block* b) {
  (b->prev_free ? b->prev_free->next_free : free_head_) = b->next_free;
  if (b->next_free) b->next_free->prev_free = b->prev_free;
}

StoragePool::Block* StoragePool::new_chunk(size_t payload_bytes) {
  static_assert(sizeof(Block) == 64 && sizeof(Chunk) == 64, "tags are one cache line");
  const size_t bytes = round_up(sizeof(Chunk) + sizeof(Block) + payload_bytes + sizeof(Block), size_t{1} << 20);
  Chunk* c = static_cast<Chunk*>(std::aligned_alloc(kAlign, bytes));
  if (!c) throw Error(str("StoragePool: out of memory allocating a chunk of ", bytes, " bytes"));
  std::memset(static_cast<void*>(c), 0, bytes);  // resident now, not in some later frame
  c->next = chunks_;
  c->bytes = bytes;
  chunks_ = c;
  Block* b = c->first();
  b->size = bytes - sizeof(Chunk) - sizeof(Block);
  b->prev_size = 0;
  b->free = true;
  Block* sentinel = b->next();
  sentinel->size = sizeof(Block);
  sentinel->prev_size = b->size;
  sentinel->free = false;
  POOL_POISON(b->payload(), b->size - sizeof(Block));
  link_free(b);
  free_large_ += b->size;
  st_.bytes_cached += b->size;
  st_.bytes_held += bytes;
  st_.peak_bytes = std::max(st_.peak_bytes, st_.bytes_held);
  st_.os_allocations++;
  return b;
}

void* StoragePool::allocate_large(size_t bytes, size_t* capacity) {
  const size_t need = sizeof(Block) + round_up(bytes + kRedzone, kAlign);
  std::lock_guard<std::mutex> lock(mu_);
  Block* b = free_head_;
  while (b && b->size < need) b = b->next_free;
  if (b)
    st_.reuses++;
  else
    b = new_chunk(std::max(need - sizeof(Block), kChunk - 3 * sizeof(Block)));
  if (b->size - need >= kMinSplit + sizeof(Block)) {  // split: the rest stays free in b's place
    Block* rest = reinterpret_cast<Block*>(reinterpret_cast<char*>(b) + need);
    POOL_UNPOISON(rest, sizeof(Block));
    rest->size = b->size - need;
    rest->prev_size = need;
    rest->free = true;
    rest->prev_free = b->prev_free;
    rest->next_free = b->next_free;
    (rest->prev_free ? rest->prev_free->next_free : free_head_) = rest;
    if (rest->next_free) rest->next_free->prev_free = rest;
    rest->next()->prev_size = rest->size;
    b->size = need;
  } else {
    unlink_free(b);
  }
  b->free = false;
  free_large_ -= b->size;
  count_in_use(b->size);
  large_in_use_ += b->size;
  frame_peak_ = std::max(frame_peak_, large_in_use_);
  POOL_UNPOISON(b->payload(), bytes);
  POOL_POISON(b->payload() + bytes, b->size - sizeof(Block) - bytes);
  *capacity = b->size - sizeof(Block) - kRedzone;
  return b->payload();
}

void StoragePool::release_large(void* block) {
  std::lock_guard<std::mutex> lock(mu_);
  Block* b = reinterpret_cast<Block*>(static_cast<char*>(block) - sizeof(Block));
  COMAC_CHECK(!b->free, "StoragePool: a block released twice");
  POOL_POISON(b->payload(), b->size - sizeof(Block));
  st_.bytes_in_use -= b->size;
  st_.bytes_cached += b->size;
  large_in_use_ -= b->size;
  free_large_ += b->size;
  b->free = true;
  Block* prev = b->prev();
  Block* next = b->next();
  if (prev && prev->free) {  // prev is linked already: it grows over b (and next)
    prev->size += b->size;
    POOL_POISON(b, sizeof(Block));
    b = prev;
    if (next->free) {
      unlink_free(next);
      b->size += next->size;
      POOL_POISON(next, sizeof(Block));
    }
  } else if (next->free) {  // b takes next's place in the list
    b->size += next->size;
    b->prev_free = next->prev_free;
    b->next_free = next->next_free;
    (b->prev_free ? b->prev_free->next_free : free_head_) = b;
    if (b->next_free) b->next_free->prev_free = b;
    POOL_POISON(next, sizeof(Block));
  } else {
    link_free(b);
  }
  b->next()->prev_size = b->size;
}

void StoragePool::begin_frame() {
  std::lock_guard<std::mutex> lock(mu_);
  frame_start_ = frame_peak_ = large_in_use_;
  for (SmallClass& c : small_) c.frame_peak = c.live;
  in_frame_ = true;
}

// Headroom is topped up to (1 + headroom) x the largest frame only when what is free falls
// below (1 + headroom / 2) x: a frame a little larger than the largest so far adds nothing.
// Large memory counts bytes above the frame's start; small classes count blocks alive at once.
void StoragePool::end_frame() {
  std::lock_guard<std::mutex> lock(mu_);
  if (!in_frame_) return;  // no begin_frame(): nothing measured
  in_frame_ = false;
  st_.frame_transient = std::max(st_.frame_transient, frame_peak_ - std::min(frame_peak_, frame_start_));
  if (headroom_ <= 0) return;
  const double t = static_cast<double>(st_.frame_transient);
  if (static_cast<double>(free_large_) < (1.0 + headroom_ / 2) * t) {
    new_chunk(static_cast<size_t>((1.0 + headroom_) * t) - free_large_);
    st_.reservations++;
  }
  // Every small class keeps at least two slabs spare, used so far or not: tensors of a deep
  // level (a few voxels, a kernel map's few pairs) move to another class when a frame grows,
  // and a class's count can jump by more than any fraction of its few. All nine: about 330 KiB.
  for (int i = 0; i < kSmallClasses; ++i) {
    SmallClass& c = small_[i];
    c.max_peak = std::max(c.max_peak, c.frame_peak);
    const double peak = static_cast<double>(c.max_peak);
    const double spare = std::max(headroom_ * peak, static_cast<double>(2 * kSlab));
    if (static_cast<double>(c.total) >= peak + spare / 2) continue;
    while (static_cast<double>(c.total) < peak + spare) {
      add_slab(i);
      st_.reservations++;
    }
  }
}

void StoragePool::set_headroom(double fraction) {
  COMAC_CHECK(fraction >= 0 && fraction <= 16, "StoragePool: headroom ", fraction, " is outside [0, 16]");
  std::lock_guard<std::mutex> lock(mu_);
  headroom_ = fraction;
}

double StoragePool::headroom() const {
  std::lock_guard<std::mutex> lock(mu_);
  return headroom_;
}

PoolStats StoragePool::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  PoolStats s = st_;
  for (Block* b = free_head_; b; b = b->next_free) s.largest_free = std::max(s.largest_free, b->size - sizeof(Block) - kRedzone);
  return s;
}

void StoragePool::trim() {
  std::lock_guard<std::mutex> lock(mu_);
  for (Chunk** link = &chunks_; *link;) {
    Chunk* c = *link;
    Block* b = c->first();
    if (b->free && b->size == c->bytes - sizeof(Chunk) - sizeof(Block)) {
      unlink_free(b);
      free_large_ -= b->size;
      st_.bytes_cached -= b->size;
      st_.bytes_held -= c->bytes;
      *link = c->next;
      POOL_UNPOISON(c, c->bytes);
      std::free(c);
    } else {
      link = &c->next;
    }
  }
}

void StoragePool::reset_peak() {
  std::lock_guard<std::mutex> lock(mu_);
  st_.peak_bytes = st_.bytes_held;
  st_.peak_in_use = st_.bytes_in_use;
}

Storage* Storage::create(size_t bytes) {
  size_t cap = 0;
  StoragePool& pool = StoragePool::current();
  void* block = pool.allocate(bytes + kHeader, &cap);
  Storage* s = new (block) Storage();
  s->pool_ = &pool;
  s->owned_ = true;
  s->bytes_ = bytes;
  s->capacity_ = cap;
  s->data_ = static_cast<char*>(block) + kHeader;
  return s;
}

Storage* Storage::wrap(void* data, size_t bytes) {
  size_t cap = 0;
  StoragePool& pool = StoragePool::current();
  void* block = pool.allocate(kHeader, &cap);
  Storage* s = new (block) Storage();
  s->pool_ = &pool;
  s->owned_ = false;
  s->bytes_ = bytes;
  s->capacity_ = cap;
  s->data_ = data;
  return s;
}

void Storage::release() {
  if (refs_.fetch_sub(1, std::memory_order_acq_rel) != 1) return;
  size_t cap = capacity_;
  StoragePool* pool = pool_;
  this->~Storage();
  pool->release(this, cap);
}

}  // namespace comac
