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

