// Storage: a reference-counted, 64-byte-aligned buffer that tensors share.
//
// Why a pool: on these VMs the first touch of a fresh 4 KiB page costs ~13 us, so a buffer
// handed back to the system and taken again every frame is the largest cost a careless engine
// pays. Every owned Storage comes from the StoragePool, which keeps freed blocks in size-class
// free lists and never returns them to the OS until trim(): once a frame loop is warm, tensor
// creation does no heap allocation at all.
#pragma once
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <mutex>

namespace comac {

struct PoolStats {
  size_t bytes_in_use = 0;     // held by live storages
  size_t bytes_cached = 0;     // freed blocks kept for reuse
  size_t peak_bytes = 0;       // high water of in_use + cached (what the process holds)
  size_t peak_in_use = 0;      // high water of in_use (peak_bytes minus this: size-class fragmentation)
  uint64_t os_allocations = 0; // blocks taken from the system (a warm loop adds none)
  uint64_t reuses = 0;         // allocations served from a free list
  uint64_t lent = 0;           // of those, served by a larger class's surplus block
};

class StoragePool {
 public:
  static StoragePool& global();
  // Returns a block of at least `bytes` (capacity written back), aligned to 64.
  void* allocate(size_t bytes, size_t* capacity);
  void release(void* block, size_t capacity);
  PoolStats stats() const;
  // Gives every cached block back to the system.
  void trim();
  // Restarts the high-water mark at what the pool holds now (benchmarks measuring one loop).
  void reset_peak();
  static size_t size_class(size_t bytes);  // the capacity a request of `bytes` gets
  // A frame boundary (the adaptation loops call it after each frame): what each class kept
  // free all through the frame just ended becomes its surplus, lendable in the next frame to a
  // request whose own class is empty (allocate()). Never called: classes stay strict.
  void end_frame();

 private:
  StoragePool() = default;
  static int class_index(size_t capacity);
  static size_t class_capacity(int index);
  static constexpr int kClasses = 256;
  static constexpr int kLendClasses = 4;  // up to one power of two up (at most 2x the request)
  mutable std::mutex mu_;
  void* free_[kClasses] = {};
  int64_t free_count_[kClasses] = {};  // blocks in free_[i]
  int64_t low_[kClasses] = {};         // the fewest free in the current frame
  int64_t lendable_[kClasses] = {};    // surplus of the frame before, not yet lent
  PoolStats st_;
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
};

}  // namespace comac
