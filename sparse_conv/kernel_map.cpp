#include "sparse_conv/kernel_map.h"

#include <algorithm>

#include "sparse_conv/radix_sort.h"
#include "tensor/arena.h"
#include "tensor/threads.h"

namespace comac::sparse {

namespace {
constexpr int64_t kSiteChunk = 1024;  // sites per chunk of the map builders (fixed: thread-count independent)

int64_t chunks_of(int64_t n) { return (n + kSiteChunk - 1) / kSiteChunk; }

// Turns per-chunk counts [chunks][K] into per-chunk write positions (offset-major order) and
// the offset starts start[0..K].
void chunk_positions(int64_t* pos, int64_t* start, const int64_t* counts, int64_t chunks, int K) {
  int64_t run = 0;
  for (int k = 0; k < K; ++k) {
    start[k] = run;
    for (int64_t c = 0; c < chunks; ++c) {
      pos[c * K + k] = run;
      run += counts[c * K + k];
    }
  }
  start[K] = run;
}
}  // namespace

void fill_table(CoordHashTable& table, const uint64_t* keys, int64_t n) {
  COMAC_CHECK(n <= INT32_MAX, "fill_table: ", n, " sites exceed the int32 index range");
  table.clear();
  table.reserve(n);
  for (int64_t i = 0; i < n; ++i) {
    bool inserted = false;
    table.insert(keys[i], static_cast<int32_t>(i), &inserted);
    COMAC_CHECK(inserted, "fill_table: site ", i, " repeats an earlier key");
  }
}

namespace {
// Pass 2 of both builders: from nb[i * 13 + h] (the site at offset h of site i, or -1), each
// chunk writes its pairs at its own positions, sites ascending.
void write_subm_pairs(SubmMap& map, const int32_t* nb, const int64_t* counts, int64_t* pos, int64_t n) {
  constexpr int H = kSubmHalf;
  const int64_t chunks = chunks_of(n);
  chunk_positions(pos, map.start, counts, chunks, H);
  map.pairs = IntTensor::empty({std::max<int64_t>(2 * map.start[H], 1)});
#pragma omp parallel for num_threads(comac::num_threads()) schedule(static) if (chunks > 1)
  for (int64_t c = 0; c < chunks; ++c) {
    int64_t at[H];
    for (int h = 0; h < H; ++h) at[h] = pos[c * H + h] - map.start[h];
    const int64_t i1 = std::min(n, (c + 1) * kSiteChunk);
    for (int64_t i = c * kSiteChunk; i < i1; ++i) {
      const int32_t* row = nb + i * H;
      for (int h = 0; h < H; ++h) {
        if (row[h] < 0) continue;
        int32_t* a = map.pairs.data() + 2 * map.start[h];
        a[at[h]] = static_cast<int32_t>(i);
        a[map.count(h) + at[h]] = row[h];
        at[h]++;
      }
    }
  }
}

bool interior(const Coord& p) {
  return p.x > kCoordMin && p.x < kCoordMax && p.y > kCoordMin && p.y < kCoordMax && p.z > kCoordMin &&
         p.z < kCoordMax;
}

// Offsets of a site on the packing limits whose neighbour would leave them: key arithmetic
// there would wrap into the next field, so they get no neighbour (there is no site there).
void clear_out_of_range(int32_t* out, const Coord& p) {
  for (int h = 0; h < kSubmHalf; ++h) {
    const int64_t x = int64_t{p.x} + subm_dx(h), y = int64_t{p.y} + subm_dy(h), z = int64_t{p.z} + subm_dz(h);
    if (!(coord_in_range(x) && coord_in_range(y) && coord_in_range(z))) out[h] = -1;
  }
}
}  // namespace

// Both builders: pass 1 is fill(i0, i1, nb) for each fixed chunk of sites, which writes
// nb[i * 13 + h] (the site at half offset h of site i, or -1); the counts per chunk and offset
// and pass 2 (write_subm_pairs) are shared.
template <class Fill>
void build_subm_map_by(SubmMap& map, int64_t n, Fill fill) {
  map.num_sites = n;
  const int64_t chunks = chunks_of(n);
  constexpr int H = kSubmHalf;
  Arena& arena = thread_arena();
  Arena::Scope scope(arena);
  int32_t* nb = arena.alloc<int32_t>(static_cast<size_t>(std::max<int64_t>(n, 1) * H));
  int64_t* counts = arena.alloc<int64_t>(static_cast<size_t>(std::max<int64_t>(chunks, 1) * H));
  int64_t* pos = arena.alloc<int64_t>(static_cast<size_t>(std::max<int64_t>(chunks, 1) * H));
#pragma omp parallel for num_threads(comac::num_threads()) schedule(static) if (chunks > 1)
  for (int64_t c = 0; c < chunks; ++c) {
    const int64_t i0 = c * kSiteChunk, i1 = std::min(n, (c + 1) * kSiteChunk);
    fill(i0, i1, nb);
    int64_t cnt[H] = {};
    for (int64_t i = i0; i < i1; ++i)
      for (int h = 0; h < H; ++h) cnt[h] += nb[i * H + h] >= 0;
    for (int h = 0; h < H; ++h) counts[c * H + h] = cnt[h];
  }
  write_subm_pairs(map, nb, counts, pos, n);
}

void build_subm_map(SubmMap& map, const uint64_t* keys, int64_t n, const CoordHashTable& table) {
  constexpr int H = kSubmHalf;
  int64_t delta[H];
  for (int h = 0; h < H; ++h) delta[h] = key_delta(subm_dx(h), subm_dy(h), subm_dz(h));
  // Look up the half neighbours of every site.
  build_subm_map_by(map, n, [&](int64_t i0, int64_t i1, int32_t* nb) {
    for (int64_t i = i0; i < i1; ++i) {
      const uint64_t key = keys[i];
      const Coord p = unpack_key(key);
      int32_t* out = nb + i * H;
      if (interior(p)) {
        uint64_t q[H];
        for (int h = 0; h < H; ++h) q[h] = key + static_cast<uint64_t>(delta[h]);
        table.find_batch(q, out, H);
        continue;
      }
      for (int h = 0; h < H; ++h) {
        const int64_t x = int64_t{p.x} + subm_dx(h), y = int64_t{p.y} + subm_dy(h), z = int64_t{p.z} + subm_dz(h);
        out[h] = coord_in_range(x) && coord_in_range(y) && coord_in_range(z)
                     ? table.find(pack_key_unchecked(p.b, static_cast<int32_t>(x), static_cast<int32_t>(y),
                                                     static_cast<int32_t>(z)))
                     : -1;  // beyond the packing limits: no site there, never a wrapped one
      }
    }
  });
}

void build_subm_map(SubmMap& map, const uint64_t* keys, int64_t n) {
  // The half offsets in five runs of one (dx, dy): h = 3g + dz + 1 for g < 4 (dz = -1, 0, 1),
  // and h = 12 (dx = dy = 0, dz = -1). Keys are signed here: a target may lie below key 0.
  constexpr int G = 5;
  int64_t base[G];
  for (int g = 0; g < G; ++g) base[g] = key_delta(subm_dx(3 * g), subm_dy(3 * g), 0);
  const auto key = [keys](int64_t j) { return static_cast<int64_t>(keys[j]); };
  // For each run, one pointer walks the keys alongside the sites (targets ascend with the
  // sites), so the up to three neighbours of a run are the keys at and just after it.
  build_subm_map_by(map, n, [&](int64_t i0, int64_t i1, int32_t* nb) {
    int64_t j[G];
    for (int g = 0; g < G; ++g) {
      const int64_t first = key(i0) + base[g] - 1;
      j[g] = first < 0 ? 0 : std::lower_bound(keys, keys + n, static_cast<uint64_t>(first)) - keys;
    }
    for (int64_t i = i0; i < i1; ++i) {
      int32_t* out = nb + i * kSubmHalf;
      for (int g = 0; g < G; ++g) {
        const int64_t t = key(i) + base[g];  // the run's dz = 0 key
        int64_t k = j[g];
        while (k < n && key(k) < t - 1) ++k;
        j[g] = k;
        const int runs = g < 4 ? 3 : 1;
        for (int d = 0; d < runs; ++d) {
          const bool hit = k < n && key(k) == t - 1 + d;
          out[3 * g + d] = hit ? static_cast<int32_t>(k) : -1;
          k += hit;
        }
      }
      const Coord p = unpack_key(keys[i]);
      if (!interior(p)) clear_out_of_range(out, p);
    }
  });
}

void build_down_map(DownMap& map, KeyTensor& parent_keys, CoordHashTable& parent_table, const uint64_t* keys,
                    int64_t n) {
  map.num_in = n;
  const int64_t chunks = chunks_of(n);
  constexpr int K = kDownVolume;
  Arena& arena = thread_arena();
  Arena::Scope scope(arena);
  const size_t nn = static_cast<size_t>(std::max<int64_t>(n, 1));
  uint64_t* pk = arena.alloc<uint64_t>(nn);
  uint64_t* uniq = arena.alloc<uint64_t>(nn);
  uint64_t* scratch = arena.alloc<uint64_t>(nn);
  int32_t* slot = arena.alloc<int32_t>(nn);
  uint8_t* parity = arena.alloc<uint8_t>(nn);
  int64_t* counts = arena.alloc<int64_t>(static_cast<size_t>(std::max<int64_t>(chunks, 1) * K));
  int64_t* pos = arena.alloc<int64_t>(static_cast<size_t>(std::max<int64_t>(chunks, 1) * K));

  // Parent key and parity of every child; counts per chunk and parity.
#pragma omp parallel for num_threads(comac::num_threads()) schedule(static) if (chunks > 1)
  for (int64_t c = 0; c < chunks; ++c) {
    int64_t cnt[K] = {};
    const int64_t i1 = std::min(n, (c + 1) * kSiteChunk);
    for (int64_t i = c * kSiteChunk; i < i1; ++i) {
      const Coord p = unpack_key(keys[i]);
      pk[i] = pack_key_unchecked(p.b, p.x >> 1, p.y >> 1, p.z >> 1);  // >> on int32 floors
      const int o = (p.x & 1) * 4 + (p.y & 1) * 2 + (p.z & 1);
      parity[i] = static_cast<uint8_t>(o);
      cnt[o]++;
    }
    for (int o = 0; o < K; ++o) counts[c * K + o] = cnt[o];
  }

  // Unique parents in first-seen order (the table dedupes), then sorted, then renumbered.
  parent_table.clear();
  parent_table.reserve(n);  // capacity for every child: no rehash below, so slots stay valid
  int64_t u = 0;
  for (int64_t i = 0; i < n; ++i) {
    bool inserted = false;
    slot[i] = static_cast<int32_t>(parent_table.insert(pk[i], 0, &inserted));
    if (inserted) uniq[u++] = pk[i];
  }
  radix_sort(uniq, scratch, u);
  parent_keys = KeyTensor::empty({u});
  for (int64_t s = 0; s < u; ++s) {
    parent_keys[s] = uniq[s];
    parent_table.value_at(parent_table.find_slot(uniq[s])) = static_cast<int32_t>(s);
  }
  map.num_out = u;

  chunk_positions(pos, map.start, counts, chunks, K);
  map.pairs = IntTensor::empty({std::max<int64_t>(2 * n, 1)});
#pragma omp parallel for num_threads(comac::num_threads()) schedule(static) if (chunks > 1)
  for (int64_t c = 0; c < chunks; ++c) {
    int64_t at[K];
    for (int o = 0; o < K; ++o) at[o] = pos[c * K + o] - map.start[o];
    const int64_t i1 = std::min(n, (c + 1) * kSiteChunk);
    for (int64_t i = c * kSiteChunk; i < i1; ++i) {
      const int o = parity[i];
      int32_t* ch = map.pairs.data() + 2 * map.start[o];
      ch[at[o]] = static_cast<int32_t>(i);
      ch[map.count(o) + at[o]] = parent_table.value_at(slot[i]);
      at[o]++;
    }
  }
}

}  // namespace comac::sparse
