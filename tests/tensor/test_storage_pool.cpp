// StoragePool: small size classes, large first-fit blocks that coalesce, frame headroom.
// Most tests use a private pool so that what other tests hold cannot change the figures.
#include <gtest/gtest.h>

#include <cstring>
#include <map>
#include <random>
#include <thread>
#include <vector>

#include "tensor/storage.h"
#include "tensor/tensor.h"

using namespace comac;

namespace {
constexpr size_t MiB = size_t{1} << 20;

struct Live {
  void* p;
  size_t bytes, cap;
  unsigned char fill;
};

// Allocates blocks of `sizes` (bytes) in order and returns them.
std::vector<Live> take(StoragePool& pool, const std::vector<size_t>& sizes) {
  std::vector<Live> out;
  for (size_t b : sizes) {
    Live l{nullptr, b, 0, 0};
    l.p = pool.allocate(b, &l.cap);
    out.push_back(l);
  }
  return out;
}

void give_back(StoragePool& pool, const std::vector<Live>& blocks) {
  for (const Live& l : blocks) pool.release(l.p, l.cap);
}

// Blocks of 64 KiB .. 1 MiB summing to about `total`, in an order set by `seed`.
std::vector<size_t> mixed_sizes(size_t total, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<size_t> size(64 << 10, 1 << 20);
  std::vector<size_t> out;
  for (size_t sum = 0; sum < total;) {
    out.push_back(size(rng));
    sum += out.back();
  }
  return out;
}
}  // namespace

TEST(StoragePool, WarmLoopReusesBlocks) {
  // A loop that creates and drops the same tensors each iteration takes nothing new from
  // the system after the first.
  auto body = [] {
    Tensor a = Tensor::empty({1000, 64});
    Tensor b = Tensor::empty({37});
    Tensor c = a.reshape({64, 1000}).clone();
    return c.numel() + b.numel();
  };
  body();
  uint64_t before = StoragePool::global().stats().os_allocations;
  for (int i = 0; i < 50; ++i) body();
  EXPECT_EQ(StoragePool::global().stats().os_allocations, before);
}

TEST(StoragePool, SizeClassesBoundSlack) {
  for (size_t b : {1u, 255u, 256u, 257u, 1000u, 4096u, 5000u, 1u << 20, (1u << 20) + 1}) {
    size_t c = StoragePool::size_class(b);
    EXPECT_GE(c, b);
    if (b > 256) {
      EXPECT_LE(c, b + b / 4 + 1) << b;
    }
  }
}

// A random mix of small and large requests, released in random order: every block is aligned,
// at least as large as asked, overlaps no live block (checked against an interval map) and
// keeps its bytes until released; the accounts return to zero in use.
TEST(StoragePool, RandomBlocksNeverOverlapAndKeepTheirBytes) {
  StoragePool pool;
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> kind(0, 9);
  std::uniform_int_distribution<size_t> small(1, 1024), large(1025, 3 * MiB);
  std::vector<Live> live;
  std::map<uintptr_t, uintptr_t> spans;  // start -> end of live blocks
  for (int op = 0; op < 3000; ++op) {
    if (live.empty() || kind(rng) < 6) {
      Live l{nullptr, kind(rng) < 5 ? small(rng) : large(rng), 0, static_cast<unsigned char>(op)};
      l.p = pool.allocate(l.bytes, &l.cap);
      ASSERT_EQ(reinterpret_cast<uintptr_t>(l.p) % 64, 0u);
      ASSERT_GE(l.cap, l.bytes);
      const uintptr_t a = reinterpret_cast<uintptr_t>(l.p), e = a + l.bytes;
      auto next = spans.lower_bound(a);
      ASSERT_TRUE(next == spans.end() || next->first >= e) << "overlaps the next live block";
      ASSERT_TRUE(next == spans.begin() || std::prev(next)->second <= a) << "overlaps the previous live block";
      spans[a] = e;
      std::memset(l.p, l.fill, l.bytes);
      live.push_back(l);
    } else {
      const size_t i = std::uniform_int_distribution<size_t>(0, live.size() - 1)(rng);
      const Live l = live[i];
      const unsigned char* c = static_cast<const unsigned char*>(l.p);
      for (size_t k = 0; k < l.bytes; k += 97) ASSERT_EQ(c[k], l.fill) << "block of op " << int(l.fill) << " overwritten";
      ASSERT_EQ(c[l.bytes - 1], l.fill);
      spans.erase(reinterpret_cast<uintptr_t>(l.p));
      pool.release(l.p, l.cap);
      live[i] = live.back();
      live.pop_back();
    }
  }
  give_back(pool, live);
  const PoolStats s = pool.stats();
  EXPECT_EQ(s.bytes_in_use, 0u);
  EXPECT_LE(s.bytes_cached, s.bytes_held);
  EXPECT_GE(s.bytes_cached + 2 * MiB * s.os_allocations, s.bytes_held) << "tags and rounding only";
}

// Released neighbours merge whatever the order: three blocks freed middle first come back as
// one region that a request of their joint size gets without the system, at the lowest address.
TEST(StoragePool, FreedNeighboursCoalesceAndFirstFitTakesTheLowest) {
  StoragePool pool;
  std::vector<Live> abc = take(pool, {4 * MiB, 4 * MiB, 4 * MiB});
  ASSERT_EQ(pool.stats().os_allocations, 1u) << "one chunk holds all three";
  ASSERT_LT(abc[0].p, abc[1].p);
  ASSERT_LT(abc[1].p, abc[2].p);
  pool.release(abc[1].p, abc[1].cap);
  // A hole of 4 MiB between two live blocks: a smaller request takes it (the lowest fit).
  size_t cap = 0;
  void* in_hole = pool.allocate(MiB, &cap);
  EXPECT_EQ(in_hole, abc[1].p);
  pool.release(in_hole, cap);
  pool.release(abc[0].p, abc[0].cap);
  pool.release(abc[2].p, abc[2].cap);
  const PoolStats s = pool.stats();
  EXPECT_EQ(s.bytes_in_use, 0u);
  EXPECT_GE(s.largest_free, 15 * MiB) << "the chunk is one free block again";
  void* joint = pool.allocate(12 * MiB, &cap);
  EXPECT_EQ(joint, abc[0].p);
  EXPECT_EQ(pool.stats().os_allocations, 1u);
  pool.release(joint, cap);
}

// Frames of other block sizes and counts than the ones before take no new memory while they
// need no more bytes: the case per-size free lists failed (a domain change in a long run).
TEST(StoragePool, FramesOfOtherSizesReuseTheSameBytes) {
  StoragePool pool;
  pool.set_headroom(0);
  pool.begin_frame();
  give_back(pool, take(pool, mixed_sizes(24 * MiB, 1)));
  pool.end_frame();
  const uint64_t os = pool.stats().os_allocations;
  for (unsigned f = 2; f < 12; ++f) {
    pool.begin_frame();
    std::vector<Live> blocks = take(pool, mixed_sizes(20 * MiB, f));
    std::shuffle(blocks.begin(), blocks.end(), std::mt19937(f));
    give_back(pool, blocks);
    pool.end_frame();
  }
  EXPECT_EQ(pool.stats().os_allocations, os);
}

// end_frame() keeps (1 + headroom) x the largest frame free: a frame 30% larger than the first
// takes nothing from the system (less than 50%: each chunk boundary may waste up to a block);
// one larger than the headroom does; headroom is measured
// from begin_frame(), not from what the process held before.
TEST(StoragePool, EndFrameKeepsHeadroomForLargerFrames) {
  StoragePool pool;
  pool.set_headroom(0.5);
  // Chunks taken inside frames (end_frame()'s own reservations excluded).
  auto taken_in_frames = [&] { return pool.stats().os_allocations - pool.stats().reservations; };
  std::vector<Live> before_frames = take(pool, {20 * MiB});  // model, data: not a frame's
  pool.begin_frame();
  give_back(pool, take(pool, mixed_sizes(30 * MiB, 3)));
  pool.end_frame();
  PoolStats s = pool.stats();
  EXPECT_GE(s.frame_transient, 30 * MiB);
  EXPECT_LT(s.frame_transient, 32 * MiB);
  // One chunk for the large headroom, and two slabs for each small class (this test takes no
  // small block, so every slab is a reservation).
  const uint64_t reserved = s.reservations - (s.slabs);
  EXPECT_EQ(reserved, 1u);
  EXPECT_GE(s.bytes_cached, s.frame_transient * 3 / 2);
  const uint64_t os = taken_in_frames();
  pool.begin_frame();  // 17% larger: no new memory, and above (1 + headroom / 2) x: no top-up
  give_back(pool, take(pool, mixed_sizes(35 * MiB, 4)));
  pool.end_frame();
  EXPECT_EQ(taken_in_frames(), os) << "within the headroom";
  EXPECT_EQ(pool.stats().reservations - pool.stats().slabs, 1u);
  pool.begin_frame();  // 30% larger: still no new memory; the headroom is topped up after it
  give_back(pool, take(pool, mixed_sizes(39 * MiB, 6)));
  pool.end_frame();
  EXPECT_EQ(taken_in_frames(), os) << "within the headroom";
  EXPECT_EQ(pool.stats().reservations - pool.stats().slabs, 2u);
  EXPECT_GE(pool.stats().bytes_cached, pool.stats().frame_transient * 3 / 2);
  pool.begin_frame();
  give_back(pool, take(pool, mixed_sizes(90 * MiB, 5)));
  pool.end_frame();
  EXPECT_GT(taken_in_frames(), os) << "beyond the headroom";
  give_back(pool, before_frames);
  EXPECT_THROW(pool.set_headroom(-1), Error);
}

// Small classes keep the most blocks a frame held at once plus headroom x that (at least two
// slabs): a frame holding 20% more small blocks than the first takes no slab from the system.
TEST(StoragePool, EndFrameKeepsHeadroomForSmallBlocks) {
  StoragePool pool;
  pool.set_headroom(0.5);
  auto frame = [&](size_t n, size_t bytes) {
    pool.begin_frame();
    give_back(pool, take(pool, std::vector<size_t>(n, bytes)));
    pool.end_frame();
  };
  auto taken_in_frames = [&] { return pool.stats().os_allocations - pool.stats().reservations; };
  frame(130, 300);  // 5 slabs of 32 (160 blocks) < 130 + 65 / 2: topped up to >= 130 + 65 (7 slabs)
  const uint64_t in_frames = taken_in_frames();
  EXPECT_EQ(pool.stats().reservations, 2u + 2 * 8) << "two slabs in each of the 8 other classes";
  EXPECT_EQ(pool.stats().frame_transient, 0u) << "small blocks are not counted as large bytes";
  frame(160, 300);
  EXPECT_EQ(taken_in_frames(), in_frames);
  frame(400, 300);
  EXPECT_GT(taken_in_frames(), in_frames) << "beyond the headroom";
  // A class never used so far has two slabs spare: 60 blocks of it in one frame take none.
  const uint64_t few = taken_in_frames();
  frame(60, 1000);
  EXPECT_EQ(taken_in_frames(), few);
}

// trim() returns chunks with nothing live in them and keeps the others and the small slabs.
TEST(StoragePool, TrimGivesBackWhollyFreeChunks) {
  StoragePool pool;
  std::vector<Live> big = take(pool, {40 * MiB});  // a chunk of its own
  std::vector<Live> kept = take(pool, {MiB, 100});
  give_back(pool, big);
  const size_t held = pool.stats().bytes_held;
  pool.trim();
  PoolStats s = pool.stats();
  EXPECT_LE(s.bytes_held + 40 * MiB, held);
  EXPECT_GE(s.bytes_held, s.bytes_in_use + s.bytes_cached);
  const uint64_t os = s.os_allocations;
  size_t cap = 0;
  void* small = pool.allocate(200, &cap);  // from the kept slab
  EXPECT_EQ(pool.stats().os_allocations, os);
  pool.release(small, cap);
  give_back(pool, kept);
}

TEST(StoragePool, AStorageGoesBackToThePoolItCameFromWhicheverThreadDropsIt) {
  // Taken under a ScopedStoragePool (a private pool), dropped after the scope ended and on
  // another thread: it still returns to the private pool, not to the global one.
  StoragePool mine;
  const size_t global_before = StoragePool::global().stats().bytes_in_use;
  Tensor t;
  {
    ScopedStoragePool scope(mine);
    EXPECT_EQ(&StoragePool::current(), &mine);
    t = Tensor::empty({4096});
    std::thread other([] { EXPECT_EQ(&StoragePool::current(), &StoragePool::global()); });  // per thread
    other.join();
  }
  EXPECT_EQ(&StoragePool::current(), &StoragePool::global());
  const size_t in_mine = mine.stats().bytes_in_use;
  EXPECT_GE(in_mine, 4096 * sizeof(float));
  EXPECT_EQ(StoragePool::global().stats().bytes_in_use, global_before);
  std::thread dropper([t = std::move(t)]() mutable { t = Tensor(); });
  dropper.join();
  EXPECT_EQ(mine.stats().bytes_in_use, 0u);
  EXPECT_EQ(StoragePool::global().stats().bytes_in_use, global_before);
}

#if defined(__SANITIZE_ADDRESS__)
// AddressSanitizer sees blocks cut from a chunk: a write one past a large tensor, or into a
// released one, is caught although the memory belongs to the pool.
TEST(StoragePoolDeathTest, AsanCatchesOverflowAndUseAfterRelease) {
  EXPECT_DEATH(
      {
        Tensor t = Tensor::empty({5000});
        volatile float* p = t.data();
        p[5000] = 1;
      },
      "AddressSanitizer");
  EXPECT_DEATH(
      {
        volatile float* p = nullptr;
        {
          Tensor t = Tensor::empty({5000});
          p = t.data();
        }
        p[10] = 1;
      },
      "AddressSanitizer");
}
#endif
