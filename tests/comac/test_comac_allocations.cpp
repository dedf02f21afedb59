#include <gtest/gtest.h>

#include "autograd/tape.h"
#include "comac/methods/comac/comac_method.h"
#include "tensor/storage.h"
#include "tests/comac/method_fixtures.h"
#include "tests/support/test_support.h"

using namespace comac;

// The steady-state frame loop does no heap allocation once warmed up: no operator new, no new
// block from the system for tensor storage.
TEST(ComacAllocations, WarmFrameLoopAllocatesNothing) {
  models::SourceModel src = test::tiny_source(11);
  methods::ComacSettings s;
  s.n_q = 32;
  s.n_enq = 8;
  s.tau_cf = 0.0;
  s.lr = 1e-3;
  s.resize = {0.5, 0.75};
  s.rotate = {90, 180};
  methods::ComacMethod m(src, s, 3);
  Rng rng(12);
  std::vector<data::Frame> frames;
  for (int i = 0; i < 4; ++i) frames.push_back(test::random_frame(rng, 300));
  for (int warm = 0; warm < 2; ++warm)
    for (auto& f : frames) {
      m.step(f);
      ag::tape().reset();
    }
  const uint64_t news = test::operator_new_calls();
  const uint64_t blocks = StoragePool::global().stats().os_allocations;
  for (auto& f : frames) {
    m.step(f);
    ag::tape().reset();
  }
  EXPECT_EQ(test::operator_new_calls() - news, 0u) << "operator new calls in a warm frame loop";
  EXPECT_EQ(StoragePool::global().stats().os_allocations - blocks, 0u) << "new storage blocks in a warm loop";
}
