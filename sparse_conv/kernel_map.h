// Kernel maps (rulebooks) between the sites of sparse levels. Sites of a level are unique keys
// in ascending order (coords.h), so every pair list below is ascending in both of its columns:
// a neighbour at a fixed offset of an ascending list of sites is ascending too, and so is the
// parent floor(c/2) of the children that share one parity. The convolutions tile their
// output by binary search in these lists (conv.h). Lists are built with fixed chunks and
// per-chunk prefix sums, so their order does not depend on the thread count.
#pragma once
#include <cstdint>

#include "sparse_conv/coords.h"
#include "sparse_conv/hash_table.h"
#include "tensor/tensor.h"

namespace comac::sparse {

// Submanifold 3x3x3 map of one level (output sites = input sites). Only the 13 half offsets
// h = 0..12 (those before the centre) are stored: a pair (a, b) of offset h says site b sits
// at c_a + d_h, which is also the pair (b, a) of the mirror offset 26 - h; the centre offset
// is the identity and stores nothing.
struct SubmMap {
  int64_t num_sites = 0;
  IntTensor pairs;                    // [2 * half_pairs()]: for each h, its a-list then its b-list
  int64_t start[kSubmHalf + 1] = {};  // pairs of offset h are [start[h], start[h+1])
  int64_t count(int h) const { return start[h + 1] - start[h]; }
  const int32_t* site(int h) const { return pairs.data() + 2 * start[h]; }
  const int32_t* neighbour(int h) const { return site(h) + count(h); }
  int64_t half_pairs() const { return start[kSubmHalf]; }
  // Rulebook entries as SparseConvNet counts them: the centre plus both directions of each pair.
  int64_t rulebook_pairs() const { return num_sites + 2 * half_pairs(); }
};

// From the sorted unique keys[0..n) alone: the keys are walked alongside the sites, one
// pointer per (dx, dy) run of offsets (a neighbour's key is key + delta, and the targets of
// ascending sites ascend), with no hash probe. What MapCache builds.
void build_subm_map(SubmMap& map, const uint64_t* keys, int64_t n);
// The same map by querying the 13 half offsets of every site in `table` (key -> site index of
// keys[0..n)): the hash-table reading, kept as the benchmarks' and tests' second opinion.
void build_subm_map(SubmMap& map, const uint64_t* keys, int64_t n, const CoordHashTable& table);

// Kernel 2, stride 2 down-sampling from a level to the next: the parent of child c is
// floor(c / 2) (arithmetic shift, so negative coordinates round down), and offset
// o = (x&1)*4 + (y&1)*2 + (z&1). Every child has exactly one parent, and a parent at most one
// child per offset, so each offset's list is conflict-free in both directions. The transposed
// (up-sampling) convolution reuses this map with its columns swapped.
struct DownMap {
  int64_t num_in = 0, num_out = 0;      // children (fine level), parents (coarse level)
  IntTensor pairs;                      // [2 * num_in]: for each o, its child list then its parent list
  int64_t start[kDownVolume + 1] = {};  // pairs of offset o are [start[o], start[o+1])
  int64_t count(int o) const { return start[o + 1] - start[o]; }
  const int32_t* child(int o) const { return pairs.data() + 2 * start[o]; }
  const int32_t* parent(int o) const { return child(o) + count(o); }
};

// From the sorted children keys[0..n): the sorted unique parents (parent_keys), a table of
// them (parent_table: key -> parent index; cleared and refilled) and the map.
void build_down_map(DownMap& map, KeyTensor& parent_keys, CoordHashTable& parent_table, const uint64_t* keys,
                    int64_t n);

// Fills `table` with keys[i] -> i (keys unique). Serial: it runs once per level and frame.
void fill_table(CoordHashTable& table, const uint64_t* keys, int64_t n);

}  // namespace comac::sparse
