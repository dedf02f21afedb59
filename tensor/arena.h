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
  // A stack mark: everything allocated after it is released by rewind(mark). Kernels take
  // their scratch inside a Scope so that nested users of one arena never clobber each other.
  struct Mark {
    size_t chunk, offset, used;
  };
  Mark mark() const { return {current_, offset_, used_total_}; }
  void rewind(const Mark& m) {
    current_ = m.chunk;
    offset_ = m.offset;
    used_total_ = m.used;
  }
  class Scope {
   public:
    explicit Scope(Arena& a) : a_(a), m_(a.mark()) {}
    ~Scope() { a_.rewind(m_); }
    Scope(const Scope&) = delete;
    Scope& operator=(const Scope&) = delete;

   private:
    Arena& a_;
    Mark m_;
  };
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
// Resets the arena of the calling thread and of each thread of comac's OpenMP team (call it
// between frames, outside any kernel and any Arena::Scope): an arena that grew by doubling its
// chunks during the first frames becomes one chunk of its high water.
void reset_thread_arenas();

}  // namespace comac
