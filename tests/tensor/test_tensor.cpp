#include <gtest/gtest.h>

#include "tensor/arena.h"
#include "tensor/storage.h"
#include "tensor/tensor.h"
#include "tests/support/test_support.h"

using namespace comac;

TEST(Tensor, ShapeAndAlignment) {
  Tensor t = Tensor::zeros({2, 3, 4});
  EXPECT_EQ(t.dim(), 3);
  EXPECT_EQ(t.numel(), 24);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(t.data()) % 64, 0u);
  for (int64_t i = 0; i < t.numel(); ++i) EXPECT_EQ(t[i], 0.0f);
}

TEST(Tensor, ViewsShareStorage) {
  Tensor t = Tensor::empty({4, 3});
  for (int64_t i = 0; i < 12; ++i) t[i] = static_cast<float>(i);
  Tensor r = t.reshape({2, -1});
  EXPECT_EQ(r.shape(), Shape({2, 6}));
  EXPECT_TRUE(r.shares_storage(t));
  Tensor s = t.slice(1, 3);
  EXPECT_EQ(s.shape(), Shape({2, 3}));
  EXPECT_EQ(s[0], 3.0f);  // row 1 starts at element 3
  s[0] = 100.0f;
  EXPECT_EQ(t[3], 100.0f);
  Tensor row = t.select(2);
  EXPECT_EQ(row.shape(), Shape({3}));
  EXPECT_EQ(row[1], 7.0f);
  Tensor c = t.clone();
  c[0] = -1;
  EXPECT_EQ(t[0], 0.0f);
}

TEST(Tensor, ShapeErrorsNameTheShapes) {
  Tensor t = Tensor::empty({4, 3});
  try {
    (void)t.reshape({5, 3});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("[4, 3]"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("[5, 3]"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)t.slice(2, 5), Error);
  EXPECT_THROW((void)t.select(4), Error);
  EXPECT_THROW((void)Tensor::empty({1, 2, 3, 4}).reshape({1, 1, 1, 2, 12}), Error);
  Tensor u = Tensor::empty({3, 4});
  EXPECT_THROW(t.copy_from(u), Error);
  EXPECT_THROW(check_shape(t, {3, 4}, "weights"), Error);
}

TEST(Tensor, IndexTensorsAndWrap) {
  LongTensor l = LongTensor::full({5}, int64_t{1} << 40);
  EXPECT_EQ(l[4], int64_t{1} << 40);
  IntTensor i = IntTensor::zeros({2, 2});
  EXPECT_EQ(i.numel(), 4);
  float buf[6] = {1, 2, 3, 4, 5, 6};
  Tensor w = Tensor::wrap(buf, {2, 3});
  EXPECT_EQ(w.at(1, 2), 6.0f);
  w.at(0, 0) = 9;
  EXPECT_EQ(buf[0], 9.0f);
}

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
    if (b > 256) EXPECT_LE(c, b + b / 4 + 1) << b;
  }
}

TEST(Arena, RewindsAndCoalesces) {
  Arena a(4096);
  void* p1 = a.allocate(1000);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(p1) % 64, 0u);
  a.allocate(10000);  // spills into a second chunk
  a.allocate(50000);
  uint64_t sys = a.system_allocations();
  a.reset();  // coalesces into one chunk holding the high water
  uint64_t after_reset = a.system_allocations();
  EXPECT_GT(after_reset, sys);
  for (int it = 0; it < 5; ++it) {
    a.allocate(1000);
    a.allocate(10000);
    a.allocate(50000);
    a.reset();
  }
  EXPECT_EQ(a.system_allocations(), after_reset);
  Tensor t = Tensor::in_arena(a, {10, 10});
  EXPECT_EQ(t.numel(), 100);
}

TEST(StoragePool, TrimKeepsAccountsAndSmallSlabs) {
  { Tensor a = Tensor::empty({1000000}), b = Tensor::empty({3}); }
  StoragePool::global().trim();
  PoolStats s = StoragePool::global().stats();
  // What stays cached after a trim is only small slab blocks (<= 4 KiB each).
  EXPECT_LT(s.bytes_cached, size_t{64} << 20);
  Tensor c = Tensor::empty({2});  // served from a slab: no new system block
  uint64_t before = StoragePool::global().stats().os_allocations;
  Tensor d = Tensor::empty({5});
  EXPECT_EQ(StoragePool::global().stats().os_allocations, before);
}

// Lending between size classes (StoragePool::end_frame): a frame whose request finds its own
// class empty takes a larger class's block only if that class kept it free all through the
// frame before; the block goes back to its own class; a block the larger class needed in the
// last frame is never lent; and without frame boundaries the classes stay strict. The pool is
// global, so the sizes here (~5 MB) are ones no other test of this binary uses.
TEST(StoragePool, LendsOnlyALargerClassSurplusAfterAFrameBoundary) {
  StoragePool& pool = StoragePool::global();
  pool.trim();
  const size_t big = StoragePool::size_class(5u << 20), small = StoragePool::size_class(4u << 20);
  ASSERT_GT(big, small);
  ASSERT_LE(big, 2 * small);  // within the classes a request may borrow from
  size_t cap = 0;
  void* first = pool.allocate(big, &cap);
  pool.release(first, cap);  // one free block of the big class
  pool.end_frame();  // a boundary: the big block's surplus is counted from here
  uint64_t os = pool.stats().os_allocations;
  // Frame 1: the big block stays free throughout; the small class gets a block of its own.
  void* s1 = pool.allocate(small, &cap);
  EXPECT_EQ(cap, small);
  EXPECT_EQ(pool.stats().os_allocations, os + 1) << "no surplus known yet: the classes are strict";
  pool.release(s1, cap);
  pool.end_frame();
  // Frame 2: two small requests at once: the first takes the small class's block, the second
  // borrows the big class's surplus block (no new memory) and returns it to the big class.
  os = pool.stats().os_allocations;
  const uint64_t lent = pool.stats().lent;
  size_t c1 = 0, c2 = 0;
  void* a = pool.allocate(small, &c1);
  void* b = pool.allocate(small, &c2);
  EXPECT_EQ(c1, small);
  EXPECT_EQ(c2, big);
  EXPECT_EQ(pool.stats().os_allocations, os);
  EXPECT_EQ(pool.stats().lent, lent + 1);
  pool.release(a, c1);
  pool.release(b, c2);
  pool.end_frame();
  // Frame 3: the big class needed its block in frame 2 (it was lent), so it has no surplus:
  // a big request gets it back, and two more small requests take one fresh block.
  size_t cb = 0;
  void* g = pool.allocate(big, &cb);
  EXPECT_EQ(cb, big);
  EXPECT_EQ(pool.stats().os_allocations, os) << "the big block came back to its own class";
  size_t d1 = 0, d2 = 0;
  void* x = pool.allocate(small, &d1);
  void* y = pool.allocate(small, &d2);
  EXPECT_EQ(d2, small);
  EXPECT_EQ(pool.stats().os_allocations, os + 1);
  for (auto [p, c] : {std::pair<void*, size_t>{g, cb}, {x, d1}, {y, d2}}) pool.release(p, c);
  pool.trim();
}
