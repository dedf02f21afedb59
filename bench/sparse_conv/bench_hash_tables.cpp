// The coordinate hash table against std::unordered_map, absl::flat_hash_map and
// tsl::robin_map on a frame's voxel keys: building the table (reserved), and the submanifold
// map's lookups (13 half neighbours of every voxel, hits and misses). Args: frame, table,
// threads (lookups only; parallel over voxels). Tables: 0 comac (batched lookups, as the map
// builder runs them), 1 comac one key at a time, 2 std::unordered_map, 3 absl::flat_hash_map,
// 4 tsl::robin_map with its default hash (std::hash: the identity on integers), 5
// tsl::robin_map with a mixing hash (murmur3's finalizer): its best setting here. The
// identity hash and a power-of-two table keep only the low (z) bits of a packed coordinate,
// which is why 4 collapses.
#include <absl/container/flat_hash_map.h>
#include <benchmark/benchmark.h>
#include <tsl/robin_map.h>

#include <unordered_map>

#include "bench/common/bench_frames.h"
#include "sparse_conv/hash_table.h"
#include "tensor/threads.h"

using namespace comac;
using namespace comac::sparse;
using comac::bench::BenchFrame;

namespace {
const char* kNames[] = {"comac (batched)", "comac", "std::unordered_map", "absl::flat_hash_map",
                        "tsl::robin_map (std::hash)", "tsl::robin_map (fmix64)"};

struct Fmix64 {
  size_t operator()(uint64_t k) const {
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdull;
    k ^= k >> 33;
    k *= 0xc4ceb9fe1a85ec53ull;
    return k ^ (k >> 33);
  }
};

struct Ours {
  CoordHashTable t;
  void build(const KeyTensor& k) {
    t.clear();
    t.reserve(k.numel());
    for (int64_t i = 0; i < k.numel(); ++i) t.insert(k[i], static_cast<int32_t>(i));
  }
  int32_t find(uint64_t key) const { return t.find(key); }
  static constexpr bool kBatched = false;
};
struct OursBatched : Ours {
  static constexpr bool kBatched = true;
};
template <class Map>
struct Std {
  Map m;
  void build(const KeyTensor& k) {
    m.clear();
    m.reserve(static_cast<size_t>(k.numel()));
    for (int64_t i = 0; i < k.numel(); ++i) m.emplace(k[i], static_cast<int32_t>(i));
  }
  int32_t find(uint64_t key) const {
    auto it = m.find(key);
    return it == m.end() ? -1 : it->second;
  }
  static constexpr bool kBatched = false;
};

int64_t delta(int h) { return key_delta(subm_dx(h), subm_dy(h), subm_dz(h)); }

template <class T>
void run(benchmark::State& state, bool lookups) {
  const BenchFrame& f = bench::bench_frame(state.range(0));
  set_num_threads(static_cast<int>(state.range(2)));
  state.SetLabel(f.name + " " + kNames[state.range(1)]);
  T table;
  table.build(f.keys);
  const int64_t n = f.keys.numel();
  const uint64_t* keys = f.keys.data();
  int64_t hits = 0;
  for (auto _ : state) {
    if (!lookups) {
      table.build(f.keys);
      continue;
    }
    hits = 0;
#pragma omp parallel for num_threads(comac::num_threads()) schedule(static) reduction(+ : hits)
    for (int64_t i = 0; i < n; ++i) {
      if constexpr (T::kBatched) {
        uint64_t q[kSubmHalf];
        int32_t r[kSubmHalf];
        for (int h = 0; h < kSubmHalf; ++h) q[h] = keys[i] + static_cast<uint64_t>(delta(h));
        table.t.find_batch(q, r, kSubmHalf);
        for (int h = 0; h < kSubmHalf; ++h) hits += r[h] >= 0;
      } else {
        for (int h = 0; h < kSubmHalf; ++h) hits += table.find(keys[i] + static_cast<uint64_t>(delta(h))) >= 0;
      }
    }
    benchmark::DoNotOptimize(hits);
  }
  const double ops = lookups ? 13.0 * n : static_cast<double>(n);
  state.counters[lookups ? "lookups/s" : "inserts/s"] = benchmark::Counter(ops, benchmark::Counter::kIsIterationInvariantRate);
  if (lookups) state.counters["hit_rate"] = static_cast<double>(hits) / ops;
}

template <bool Lookups>
void dispatch(benchmark::State& state) {
  switch (state.range(1)) {
    case 0: run<OursBatched>(state, Lookups); break;
    case 1: run<Ours>(state, Lookups); break;
    case 2: run<Std<std::unordered_map<uint64_t, int32_t>>>(state, Lookups); break;
    case 3: run<Std<absl::flat_hash_map<uint64_t, int32_t>>>(state, Lookups); break;
    case 4: run<Std<tsl::robin_map<uint64_t, int32_t>>>(state, Lookups); break;
    default: run<Std<tsl::robin_map<uint64_t, int32_t, Fmix64>>>(state, Lookups); break;
  }
}
void BM_HashBuild(benchmark::State& state) { dispatch<false>(state); }
void BM_HashNeighbourLookups(benchmark::State& state) { dispatch<true>(state); }
}  // namespace

BENCHMARK(BM_HashBuild)->ArgNames({"frame", "table", "threads"})->ArgsProduct({{0, 1}, {1, 2, 3, 4, 5}, {1}})->UseRealTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HashNeighbourLookups)
    ->ArgNames({"frame", "table", "threads"})
    ->ArgsProduct({{0, 1}, {0, 1, 2, 3, 4, 5}, {1, 2}})
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);
