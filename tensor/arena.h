// Arena: a bump allocator for per-frame temporaries (kernel scratch, im2col tiles).
// reset() rewinds without freeing; when one frame needed more than the first chunk, the next
// reset() replaces the chunks by one chunk of the high-water size, so a warm loop allocates
// nothing.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace comac {

class Arena {
 public:
  explicit Arena(size_t initial_bytes = 1 << 20);
  ~Arena();
  Arena(const Arena&) = delete;
  Arena& operator=(const Arena&) = delete;

  void* allocate(size_t bytes, size_t align = 64);
  template <class T>
  T* alloc(size_t n) {
    return static_cast<T*>(allocate(n * sizeof(T), alignof(T) > 64 ? alignof(T) : 64));
  }
  void reset();
  size_t used() const { return used_total_; }
  size_t high_water() const { return high_water_; }
  size_t capacity() const;
  uint64_t system_allocations() const { return system_allocations_; }

 private:
  struct Chunk {
    char* data;
    size_t size;
  };
  void add_chunk(size_t min_bytes);
  std::vector<Chunk> chunks_;
  size_t current_ = 0;  // chunk being filled
  size_t offset_ = 0;   // in the current chunk
  size_t used_total_ = 0;
  size_t high_water_ = 0;
  uint64_t system_allocations_ = 0;
};

// The arena of the calling thread: scratch for kernels that run inside a frame.
Arena& thread_arena();

}  // namespace comac
