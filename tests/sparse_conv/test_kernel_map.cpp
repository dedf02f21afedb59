#include <gtest/gtest.h>

#include "sparse_conv/kernel_map.h"
#include "sparse_conv/map_cache.h"
#include "tensor/threads.h"
#include "tests/sparse_conv/sparse_test_util.h"

using namespace comac;
using namespace comac::sparse;
using test::C4;

namespace {
std::set<std::array<int64_t, 3>> subm_triplets(const SubmMap& m) {
  std::set<std::array<int64_t, 3>> r;
  for (int64_t i = 0; i < m.num_sites; ++i) r.insert({i, i, kSubmCentre});
  for (int h = 0; h < kSubmHalf; ++h)
    for (int64_t p = 0; p < m.count(h); ++p) {
      const int64_t a = m.site(h)[p], b = m.neighbour(h)[p];
      r.insert({b, a, h});                 // out a reads in b at offset h
      r.insert({a, b, kSubmVolume - 1 - h});  // and the mirror
    }
  return r;
}
std::set<std::array<int64_t, 3>> down_triplets(const DownMap& m) {
  std::set<std::array<int64_t, 3>> r;
  for (int o = 0; o < kDownVolume; ++o)
    for (int64_t p = 0; p < m.count(o); ++p) r.insert({m.child(o)[p], m.parent(o)[p], o});
  return r;
}
void expect_ascending(const int32_t* a, int64_t n, const char* what) {
  for (int64_t i = 1; i < n; ++i) ASSERT_LT(a[i - 1], a[i]) << what << " at " << i;
}
// The submanifold map from the sorted walk (what MapCache builds); checks on the way that the
// hash-table builder gives the same map, pair for pair and in the same order.
SubmMap walked_subm_map(const KeyTensor& keys) {
  SubmMap walked, hashed;
  build_subm_map(walked, keys.data(), keys.numel());
  CoordHashTable t;
  fill_table(t, keys.data(), keys.numel());
  build_subm_map(hashed, keys.data(), keys.numel(), t);
  EXPECT_TRUE(std::equal(walked.start, walked.start + kSubmHalf + 1, hashed.start)) << "pairs per offset";
  EXPECT_TRUE(std::equal(walked.pairs.data(), walked.pairs.data() + 2 * walked.half_pairs(), hashed.pairs.data()))
      << "the sorted walk and the hash queries list different pairs";
  return walked;
}
}  // namespace

TEST(KernelMap, SubmanifoldMatchesBruteForceAtAllDensities) {
  Rng rng(21);
  for (double density : {0.01, 0.1, 0.5, 1.0}) {
    auto sites = test::random_sites(rng, {0, -5, 3, -2}, {9, 8, 11}, density, 2);
    KeyTensor keys = test::keys_of(sites);
    const SubmMap m = walked_subm_map(keys);
    EXPECT_EQ(subm_triplets(m), test::brute_subm(sites)) << "density " << density;
    for (int h = 0; h < kSubmHalf; ++h) {
      expect_ascending(m.site(h), m.count(h), "site list");
      expect_ascending(m.neighbour(h), m.count(h), "neighbour list");
    }
  }
}

TEST(KernelMap, SubmanifoldAtThePackingLimitsDoesNotWrap) {
  // Sites on both faces of the coordinate range: a neighbour beyond a limit must not wrap
  // into the other face or into the next field.
  std::vector<C4> s;
  for (int32_t x : {kCoordMin, kCoordMin + 1, kCoordMax - 1, kCoordMax})
    for (int32_t y : {kCoordMin, kCoordMax})
      for (int32_t z : {kCoordMin, kCoordMin + 1, -1, 0, kCoordMax}) s.push_back({0, x, y, z});
  s.push_back({1, kCoordMin, kCoordMin, kCoordMin});
  std::sort(s.begin(), s.end());
  KeyTensor keys = test::keys_of(s);
  EXPECT_EQ(subm_triplets(walked_subm_map(keys)), test::brute_subm(s));
}

TEST(KernelMap, SortedWalkAcrossChunksAndBatches) {
  // Over 1,024 sites a chunk, so the walk's pointers start mid-list by binary search; three
  // batches, so runs cross batch boundaries; dense and sparse.
  Rng rng(25);
  for (double density : {0.25, 0.6}) {
    auto sites = test::random_sites(rng, {0, -12, -9, -6}, {24, 18, 14}, density, 3);
    KeyTensor keys = test::keys_of(sites);
    ASSERT_GT(keys.numel(), 3000);
    for (int threads : {1, 2}) {
      set_num_threads(threads);
      EXPECT_EQ(subm_triplets(walked_subm_map(keys)), test::brute_subm(sites)) << "density " << density;
    }
  }
  set_num_threads(2);
}

TEST(KernelMap, DownSamplingMatchesBruteForceWithNegativeCoordinates) {
  Rng rng(22);
  for (double density : {0.01, 0.1, 0.5, 1.0}) {
    auto sites = test::random_sites(rng, {0, -7, -4, -3}, {9, 7, 10}, density, 2);
    KeyTensor keys = test::keys_of(sites);
    DownMap m;
    KeyTensor parents;
    CoordHashTable pt;
    build_down_map(m, parents, pt, keys.data(), keys.numel());
    auto bp = test::brute_parents(sites);
    KeyTensor bpk = test::keys_of(bp);
    ASSERT_EQ(parents.numel(), bpk.numel());
    for (int64_t i = 0; i < bpk.numel(); ++i) EXPECT_EQ(parents[i], bpk[i]);
    EXPECT_EQ(down_triplets(m), test::brute_down(sites, bp));
    EXPECT_EQ(m.num_out, bpk.numel());
    for (int o = 0; o < kDownVolume; ++o) {
      expect_ascending(m.child(o), m.count(o), "child list");
      expect_ascending(m.parent(o), m.count(o), "parent list (one child per parent and offset)");
    }
    for (int64_t i = 0; i < parents.numel(); ++i) EXPECT_EQ(pt.find(parents[i]), i);
  }
}

TEST(KernelMap, DownSamplingToOneVoxel) {
  std::vector<C4> s = {{0, 2, 2, 2}, {0, 2, 3, 3}, {0, 3, 2, 2}, {0, 3, 3, 3}};
  KeyTensor keys = test::keys_of(s);
  MapCache c;
  c.reset(keys);
  EXPECT_EQ(c.num_sites(1), 1);
  EXPECT_EQ(unpack_key(c.keys(1)[0]), (Coord{0, 1, 1, 1}));
  EXPECT_EQ(c.num_sites(5), 1) << "a single voxel stays one voxel further down";
  EXPECT_EQ(c.down(0).count(0) + c.down(0).count(3) + c.down(0).count(4) + c.down(0).count(7), 4);
}

TEST(KernelMap, SameMapsAtOneAndTwoThreads) {
  Rng rng(23);
  auto sites = test::random_sites(rng, {0, 0, 0, 0}, {40, 30, 20}, 0.2);
  KeyTensor keys = test::keys_of(sites);
  SubmMap m[2];
  DownMap d[2];
  KeyTensor parents[2];
  for (int t = 0; t < 2; ++t) {
    set_num_threads(t + 1);
    CoordHashTable pt;
    build_subm_map(m[t], keys.data(), keys.numel());
    build_down_map(d[t], parents[t], pt, keys.data(), keys.numel());
  }
  set_num_threads(2);
  ASSERT_EQ(m[0].half_pairs(), m[1].half_pairs());
  EXPECT_TRUE(std::equal(m[0].pairs.data(), m[0].pairs.data() + 2 * m[0].half_pairs(), m[1].pairs.data()));
  EXPECT_TRUE(std::equal(d[0].pairs.data(), d[0].pairs.data() + 2 * d[0].num_in, d[1].pairs.data()));
}

TEST(MapCache, BuildsEachMapOncePerFrameAndRejectsBadSites) {
  Rng rng(24);
  auto sites = test::random_sites(rng, {0, 0, 0, 0}, {20, 20, 20}, 0.3);
  KeyTensor keys = test::keys_of(sites);
  MapCache c;
  EXPECT_THROW(c.subm(0), Error) << "no frame yet";
  for (int frame = 1; frame <= 2; ++frame) {
    c.reset(keys);
    for (int rep = 0; rep < 3; ++rep) {
      c.subm(0);
      c.subm(2);
      c.down(1);
    }
    EXPECT_EQ(c.builds(0).subm, frame);
    EXPECT_EQ(c.builds(2).subm, frame);
    EXPECT_EQ(c.builds(0).down, frame);
    EXPECT_EQ(c.builds(1).down, frame);
  }
  KeyTensor bad = keys.clone();
  std::swap(bad[0], bad[1]);
  EXPECT_THROW(c.reset(bad), Error);
  EXPECT_THROW(c.down(MapCache::kMaxLevels - 1), Error);
}

TEST(KernelMap, EmptyAndIsolatedSites) {
  MapCache c;
  c.reset(KeyTensor::empty({0}));
  EXPECT_EQ(c.subm(0).half_pairs(), 0);
  EXPECT_EQ(c.num_sites(1), 0);
  std::vector<C4> iso;
  for (int i = 0; i < 50; ++i) iso.push_back({0, 3 * i, 0, 0});
  c.reset(test::keys_of(iso));
  EXPECT_EQ(c.subm(0).half_pairs(), 0);
  EXPECT_EQ(c.subm(0).rulebook_pairs(), 50);
}
