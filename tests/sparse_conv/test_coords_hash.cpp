#include <gtest/gtest.h>

#include <algorithm>
#include <unordered_map>

#include "sparse_conv/coords.h"
#include "sparse_conv/hash_table.h"
#include "sparse_conv/radix_sort.h"
#include "tensor/random.h"

using namespace comac;
using namespace comac::sparse;

TEST(Coords, PackUnpackExactAtAndInsideTheLimits) {
  const int32_t vals[] = {kCoordMin, kCoordMin + 1, -1, 0, 1, 4095, kCoordMax - 1, kCoordMax};
  for (int32_t b : {0, 1, kBatchMax})
    for (int32_t x : vals)
      for (int32_t y : vals)
        for (int32_t z : vals) {
          const uint64_t k = pack_key(b, x, y, z);
          EXPECT_EQ(unpack_key(k), (Coord{b, x, y, z}));
          EXPECT_EQ(k >> 63, 0u) << "bit 63 stays free";
        }
}

TEST(Coords, BeyondTheLimitsIsAClearError) {
  EXPECT_THROW(pack_key(0, kCoordMax + 1, 0, 0), Error);
  EXPECT_THROW(pack_key(0, 0, kCoordMin - 1, 0), Error);
  EXPECT_THROW(pack_key(0, 0, 0, int64_t{1} << 40), Error);
  EXPECT_THROW(pack_key(kBatchMax + 1, 0, 0, 0), Error);
  EXPECT_THROW(pack_key(-1, 0, 0, 0), Error);
  try {
    pack_key(3, 5, kCoordMax + 1, 7);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("131072"), std::string::npos) << e.what();
  }
}

TEST(Coords, KeyOrderIsLexicographicOrderOfBatchXYZ) {
  Rng rng(4);
  std::vector<std::pair<uint64_t, Coord>> v;
  for (int i = 0; i < 2000; ++i) {
    Coord c{static_cast<int32_t>(rng.below(4)), static_cast<int32_t>(rng.below(20)) - 10,
            static_cast<int32_t>(rng.below(20)) - 10, static_cast<int32_t>(rng.below(1 << 18)) + kCoordMin};
    v.push_back({pack_key(c.b, c.x, c.y, c.z), c});
  }
  for (size_t i = 1; i < v.size(); ++i) {
    const Coord& a = v[i - 1].second;
    const Coord& b = v[i].second;
    const bool lex = std::tie(a.b, a.x, a.y, a.z) < std::tie(b.b, b.x, b.y, b.z);
    EXPECT_EQ(v[i - 1].first < v[i].first, lex);
  }
}

TEST(Coords, KeyDeltaMatchesPackedNeighbour) {
  for (int k = 0; k < kSubmVolume; ++k) {
    const uint64_t a = pack_key(2, -7, 100, kCoordMax - 1);
    const uint64_t b = pack_key(2, -7 + subm_dx(k), 100 + subm_dy(k), kCoordMax - 1 + subm_dz(k));
    EXPECT_EQ(a + static_cast<uint64_t>(key_delta(subm_dx(k), subm_dy(k), subm_dz(k))), b);
  }
}

TEST(Coords, SortedUniqueCheckNamesTheSite) {
  uint64_t ok[] = {1, 2, 5};
  EXPECT_NO_THROW(check_sorted_unique(ok, 3, "t"));
  uint64_t dup[] = {pack_key(0, 1, 2, 3), pack_key(0, 1, 2, 3)};
  EXPECT_THROW(check_sorted_unique(dup, 2, "t"), Error);
  uint64_t unsorted[] = {5, 4};
  EXPECT_THROW(check_sorted_unique(unsorted, 2, "t"), Error);
}

TEST(HashTable, MatchesUnorderedMapUnderRandomInsertsAndLookups) {
  Rng rng(11);
  CoordHashTable t(4);  // small start: forces several doublings
  std::unordered_map<uint64_t, int32_t> ref;
  for (int round = 0; round < 40000; ++round) {
    // Clustered keys (neighbours, negatives, the limits) and random full-range ones.
    uint64_t key;
    switch (rng.below(3)) {
      case 0:
        key = pack_key(rng.below(3), static_cast<int32_t>(rng.below(40)) - 20,
                       static_cast<int32_t>(rng.below(40)) - 20, static_cast<int32_t>(rng.below(40)) - 20);
        break;
      case 1:
        key = pack_key(rng.below(kBatchMax + 1), rng.below(2) ? kCoordMax : kCoordMin,
                       rng.below(2) ? kCoordMax - static_cast<int32_t>(rng.below(2)) : kCoordMin,
                       static_cast<int32_t>(rng.below(3)) - 1);
        break;
      default:
        key = rng.next_u64() >> 1;
    }
    if (rng.below(2)) {
      const int32_t val = static_cast<int32_t>(rng.below(1 << 30));
      bool inserted = false;
      const int64_t slot = t.insert(key, val, &inserted);
      auto [it, fresh] = ref.emplace(key, val);
      ASSERT_EQ(inserted, fresh);
      ASSERT_EQ(t.key_at(slot), key);
      ASSERT_EQ(t.value_at(slot), it->second) << "an existing key keeps its value";
    } else {
      auto it = ref.find(key);
      ASSERT_EQ(t.find(key), it == ref.end() ? -1 : it->second);
    }
  }
  EXPECT_EQ(t.size(), static_cast<int64_t>(ref.size()));
  EXPECT_LE(2 * t.size(), t.capacity()) << "load stays at most 1/2";
  EXPECT_EQ(t.capacity() & (t.capacity() - 1), 0) << "power-of-two capacity";
  for (auto& [k, v] : ref) ASSERT_EQ(t.find(k), v);
  // The batched lookup agrees with the map on present and absent keys, over batch edges.
  for (int64_t n : {1, 13, 63, 64, 65, 200}) {
    std::vector<uint64_t> q(static_cast<size_t>(n));
    std::vector<int32_t> got(static_cast<size_t>(n));
    auto it = ref.begin();
    for (auto& k : q) {
      if (rng.below(2) && it != ref.end()) k = (it++)->first;
      else k = rng.next_u64() >> 1;
    }
    t.find_batch(q.data(), got.data(), n);
    for (int64_t i = 0; i < n; ++i) {
      auto f = ref.find(q[static_cast<size_t>(i)]);
      ASSERT_EQ(got[static_cast<size_t>(i)], f == ref.end() ? -1 : f->second) << "batch of " << n << ", key " << i;
    }
  }
}

TEST(HashTable, NeverMergesKeysThatShareHashBits) {
  // Keys that differ only in bits the slot index ignores (high batch bits, far coordinates)
  // stay distinct: every key is compared whole.
  CoordHashTable t(8);
  std::vector<uint64_t> keys;
  for (int b = 0; b <= kBatchMax; b += 73)
    for (int32_t x : {kCoordMin, 0, kCoordMax}) keys.push_back(pack_key(b, x, 0, 0));
  for (size_t i = 0; i < keys.size(); ++i) t.insert(keys[i], static_cast<int32_t>(i));
  EXPECT_EQ(t.size(), static_cast<int64_t>(keys.size()));
  for (size_t i = 0; i < keys.size(); ++i) EXPECT_EQ(t.find(keys[i]), static_cast<int32_t>(i));
  EXPECT_EQ(t.find(pack_key(1, 0, 0, 0)), -1);
}

TEST(HashTable, ClearKeepsCapacityAndAnyKeyIsStorable) {
  CoordHashTable t(1000);
  const int64_t cap = t.capacity();
  for (int i = 0; i < 1000; ++i) t.insert(pack_key(0, i, -i, 0), i);
  EXPECT_EQ(t.capacity(), cap) << "reserve(1000) holds 1000 keys without growing";
  t.clear();
  EXPECT_EQ(t.size(), 0);
  EXPECT_EQ(t.capacity(), cap);
  EXPECT_EQ(t.find(pack_key(0, 5, -5, 0)), -1);
  EXPECT_EQ(t.find(~uint64_t{0}), -1);
  t.insert(~uint64_t{0}, 7);  // every 64-bit value is a key (emptiness lives in the tags)
  t.insert(0, 8);
  EXPECT_EQ(t.find(~uint64_t{0}), 7);
  EXPECT_EQ(t.find(0), 8);
  EXPECT_THROW(t.reserve(CoordHashTable::kMaxCapacity), Error) << "beyond the largest table is a clear error";
}

TEST(RadixSort, MatchesStdSort) {
  Rng rng(5);
  for (int64_t n : {0, 1, 2, 3, 255, 256, 257, 5000}) {
    std::vector<uint64_t> a(static_cast<size_t>(n)), scratch(static_cast<size_t>(n) + 1);
    for (auto& v : a) v = rng.below(4) == 0 ? rng.next_u64() : pack_key(0, rng.below(50), rng.below(9), 3);
    std::vector<uint64_t> b = a;
    radix_sort(a.data(), scratch.data(), n);
    std::sort(b.begin(), b.end());
    EXPECT_EQ(a, b) << "n = " << n;
  }
}
