// Storage: a reference-counted, 64-byte-aligned buffer that tensors share.
//
// Why a pool: on these VMs the first touch of a fresh 4 KiB page costs ~13 us, so a buffer
// handed back to the system and taken again every frame is the largest cost a careless engine
// pays. Every owned Storage comes from the StoragePool, which never returns memory to the OS
// until trim(): once a frame loop is warm, tensor creation does no heap allocation at all.
//
// Two parts. Small blocks (<= 1 KiB: headers, scalars) come from size-class free lists filled
// by slabs. Large blocks are cut from big chunks, address-ordered first fit, and coalesce with
// their free neighbours when released: what one frame frees is one contiguous region again
// for the next, whatever sizes the next frame asks for. (Per-size free lists failed here:
// a frame of another domain needs a different count of blocks per size and takes new memory
// although the pool holds enough in other sizes.) A frame larger than any before still needs
// more: end_frame() keeps `headroom` x the largest frame's transient bytes free and touched.
#pragma once
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <mutex>

namespace comac {

struct PoolStats {
  size_t bytes_in_use = 0;     // held by live storages (block tags included)
  size_t bytes_cached = 0;     // free bytes kept for reuse
  size_t bytes_held = 0;       // taken from the system: chunks and slabs (in_use + cached + chunk tags)
  size_t peak_bytes = 0;       // high water of bytes_held
  size_t peak_in_use = 0;      // high water of in_use
  size_t largest_free = 0;     // the largest free large block (what one request can get)
  size_t frame_transient = 0;  // the most large-block bytes one frame took above its start
  uint64_t os_allocations = 0; // chunks and slabs taken from the system (a warm loop adds none)
  uint64_t reuses = 0;         // allocations served without the system
  uint64_t slabs = 0;          // of those, slabs of small blocks
  uint64_t reservations = 0;   // chunks and slabs end_frame() added for headroom
};

class StoragePool {
 public:
  static StoragePool& global();  // the pool of every thread that has not chosen another
  // The calling thread's pool: global() unless a ScopedStoragePool chose another. Storages,
  // autograd nodes and tape functions come from it and go back to the pool they came from,
  // whichever thread drops them (the asynchronous mode's adapting thread has its own pool, so
  // the predicting thread's allocations never wait on its lock).
  static StoragePool& current();
  StoragePool() = default;       // a private pool (tests, a thread of its own)
  ~StoragePool();
  StoragePool(const StoragePool&) = delete;
  StoragePool& operator=(const StoragePool&) = delete;

  // Returns a block of at least `bytes` (its usable capacity written back), aligned to 64.
  void* allocate(size_t bytes, size_t* capacity);
  // `capacity` as allocate() gave it, or size_class() of the request.
  void release(void* block, size_t capacity);
  PoolStats stats() const;
  // Gives every wholly free chunk back to the system (slabs stay).
  void trim();
  // Restarts the high-water marks at what the pool holds now (benchmarks measuring one loop).
  void reset_peak();
  static size_t size_class(size_t bytes);  // the least capacity a request of `bytes` gets

  // Frame boundaries (the adaptation loops call begin_frame() before each frame and
  // end_frame() after it). end_frame() measures the frame's transient bytes (its peak in use
  // above the start) and, when the free large memory is less than (1 + headroom / 2) x the
  // largest transient seen, adds a chunk (pages touched) that brings it to (1 + headroom) x;
  // likewise each small class keeps the most blocks a frame held at once plus headroom x that
  // (at least two slabs).
  // The next frames, up to that much larger, take nothing from the system and the resident
  // size stays flat. headroom 0: only what frames used is kept.
  void begin_frame();
  void end_frame();
  void set_headroom(double fraction);  // default 0.5
  double headroom() const;

 private:
  struct Block;
  struct Chunk;
  void* allocate_large(size_t bytes, size_t* capacity);
  void release_large(void* block);
  Block* new_chunk(size_t payload_bytes);
  void link_free(Block* b);
  void unlink_free(Block* b);
  static int small_class(size_t capacity);
  static size_t small_capacity(int index);
  void count_in_use(size_t bytes);
  void add_slab(int idx);

  static constexpr int kSmallClasses = 9;  // 256 .. 1024 bytes
  mutable std::mutex mu_;
  void* small_free_[kSmallClasses] = {};
  struct SmallClass {
    int64_t total = 0, live = 0;  // blocks of the class; alive now
    int64_t frame_peak = 0;       // most alive at once in the current frame
    int64_t max_peak = 0;         // ... in any frame ended so far
  };
  SmallClass small_[kSmallClasses];
  Block* free_head_ = nullptr;  // large free blocks in address order
  Chunk* chunks_ = nullptr;
  void* slabs_ = nullptr;       // slab list (a private pool frees them)
  size_t free_large_ = 0;       // bytes in free large blocks
  size_t large_in_use_ = 0;     // bytes in live large blocks
  size_t frame_start_ = 0, frame_peak_ = 0;
  bool in_frame_ = false;
  double headroom_ = 0.5;
  PoolStats st_;
};

// Makes `pool` the calling thread's current() pool for its lifetime (then the previous one).
// The pool must outlive every storage taken from it.
class ScopedStoragePool {
 public:
  explicit ScopedStoragePool(StoragePool& pool);
  ~ScopedStoragePool();
  ScopedStoragePool(const ScopedStoragePool&) = delete;
  ScopedStoragePool& operator=(const ScopedStoragePool&) = delete;

 private:
  StoragePool* previous_;
};

// Header of every storage. Owned ones live in a pool block (header, then data at +64);
// external ones wrap memory they do not own (user buffers, arena memory).
class Storage {
 public:
  static Storage* create(size_t bytes);                  // pooled, uninitialised
  static Storage* wrap(void* data, size_t bytes);        // not owned
  void retain() { refs_.fetch_add(1, std::memory_order_relaxed); }
  void release();
  void* data() const { return data_; }
  size_t bytes() const { return bytes_; }
  bool owned() const { return owned_; }
  int use_count() const { return refs_.load(std::memory_order_relaxed); }

 private:
  Storage() = default;
  std::atomic<int> refs_{1};
  bool owned_ = true;
  size_t bytes_ = 0;
  size_t capacity_ = 0;
  void* data_ = nullptr;
  StoragePool* pool_ = nullptr;  // the one it came from (released there)
};

}  // namespace comac
