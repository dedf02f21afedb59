// The roofline's counts of one sparse conv layer (tensor/work_counter.h) against a brute-force
// count of its rulebook: every ordered pair of sites compared naively (O(n^2), no map, no
// hash), 2 FLOPs per multiply-add, pairs x cin x cout of them per pass; and the bytes by hand.
// Counting never changes the bits.
#include <gtest/gtest.h>

#include <cstdlib>

#include "sparse_conv/conv.h"
#include "sparse_conv/map_cache.h"
#include "tensor/work_counter.h"
#include "tests/sparse_conv/sparse_test_util.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::sparse;
using test::C4;

namespace {

// Pairs (in, out) of the 3x3x3 submanifold rule, the centre included: sites in one batch
// at most 1 apart on every axis.
int64_t brute_subm_pairs(const std::vector<C4>& s) {
  int64_t pairs = 0;
  for (const C4& a : s)
    for (const C4& b : s)
      pairs += a[0] == b[0] && std::abs(a[1] - b[1]) <= 1 && std::abs(a[2] - b[2]) <= 1 && std::abs(a[3] - b[3]) <= 1;
  return pairs;
}

struct Layer {
  MapCache maps;
  std::vector<C4> sites;
  explicit Layer(uint64_t seed) {
    Rng rng(seed);
    sites = test::random_sites(rng, {0, -3, 2, 5}, {7, 6, 5}, 0.3, 2);
    maps.reset(test::keys_of(sites));
  }
};

}  // namespace

TEST(SparseConvWorkCount, SubmanifoldPassesMatchBruteForcePairs) {
  Layer L(11);
  const RuleView v = subm_view(L.maps.subm(0));
  const int64_t n = static_cast<int64_t>(L.sites.size()), cin = 5, cout = 7;
  const int64_t pairs = brute_subm_pairs(L.sites);
  ASSERT_GT(pairs, n);  // some neighbours, or the case says little
  Rng rng(3);
  const Tensor x = test::random_tensor({n, cin}, rng), w = test::random_tensor({27, cin, cout}, rng),
               g = test::random_tensor({n, cout}, rng);
  const ConvDims d{cin, cout, 27};
  Tensor y = Tensor::empty({n, cout}), dx = Tensor::zeros({n, cin}), dw = Tensor::zeros({27, cin, cout});
  // Bytes by hand: the rows and W read and the rows written (an accumulated gradient is read and
  // written), and the rulebook's two int32 per listed pair (the centre lists none: pairs - n).
  const int64_t rulebook = 4 * 2 * (pairs - n);
  work::Work fwd, bin, bw;
  {
    work::Sink s(fwd);
    sparse_conv_forward(y.data(), x.data(), w.data(), v, d);
  }
  {
    work::Sink s(bin);
    sparse_conv_backward_input(dx.data(), g.data(), w.data(), v, d);
  }
  {
    work::Sink s(bw);
    sparse_conv_backward_weight(dw.data(), x.data(), g.data(), v, d);
  }
  EXPECT_EQ(fwd.flops, 2 * pairs * cin * cout);
  EXPECT_EQ(bin.flops, 2 * pairs * cin * cout);
  EXPECT_EQ(bw.flops, 2 * pairs * cin * cout);
  EXPECT_EQ(fwd.contraction_flops, fwd.flops);  // all of a sparse conv's FLOPs are its multiply-adds
  EXPECT_EQ(fwd.bytes, 4 * (n * cin + 27 * cin * cout + n * cout) + rulebook);
  EXPECT_EQ(bin.bytes, 4 * (n * cout + 27 * cin * cout + 2 * n * cin) + rulebook);
  EXPECT_EQ(bw.bytes, 4 * (n * cin + n * cout + 2 * 27 * cin * cout) + rulebook);
}

TEST(SparseConvWorkCount, DownsamplingCountsOnePairPerChild) {
  Layer L(12);
  const RuleView v = down_view(L.maps.down(0));
  const int64_t n = static_cast<int64_t>(L.sites.size()), parents = static_cast<int64_t>(test::brute_parents(L.sites).size());
  const int64_t cin = 4, cout = 6;
  Rng rng(4);
  const Tensor x = test::random_tensor({n, cin}, rng), w = test::random_tensor({8, cin, cout}, rng);
  Tensor y = Tensor::empty({parents, cout});
  work::Work fwd;
  {
    work::Sink s(fwd);
    sparse_conv_forward(y.data(), x.data(), w.data(), v, {cin, cout, 8});
  }
  EXPECT_EQ(fwd.flops, 2 * n * cin * cout);  // every child has exactly one parent
  EXPECT_EQ(fwd.bytes, 4 * (n * cin + 8 * cin * cout + parents * cout) + 4 * 2 * n);
}

TEST(SparseConvWorkCount, CountingLeavesTheBitsAndCountsNothingWithoutASink) {
  Layer L(13);
  const RuleView v = subm_view(L.maps.subm(0));
  const int64_t n = static_cast<int64_t>(L.sites.size());
  Rng rng(5);
  const Tensor x = test::random_tensor({n, 16}, rng), w = test::random_tensor({27, 16, 16}, rng);
  Tensor a = Tensor::empty({n, 16}), b = Tensor::empty({n, 16});
  sparse_conv_forward(a.data(), x.data(), w.data(), v, {16, 16, 27});
  work::Work counted;
  {
    work::Sink s(counted);
    sparse_conv_forward(b.data(), x.data(), w.data(), v, {16, 16, 27});
  }
  EXPECT_TRUE(test::bitwise_equal(a, b));
  EXPECT_GT(counted.flops, 0);
  EXPECT_FALSE(work::counting());  // the sink closed with its scope
}
