// Helpers of the sparse_conv tests: random site sets and brute-force neighbour searches that
// share no code with the engine (std::map over coordinates, no keys, no hash table).
#pragma once
#include <algorithm>
#include <array>
#include <map>
#include <set>
#include <tuple>
#include <vector>

#include "sparse_conv/coords.h"
#include "tensor/random.h"

namespace comac::test {

using C4 = std::array<int32_t, 4>;  // batch, x, y, z; std::array compares lexicographically

// Unique sites in [lo, lo + ext) per axis, each cell active with probability `density`
// (at least one), sorted lexicographically.
inline std::vector<C4> random_sites(Rng& rng, C4 lo, std::array<int32_t, 3> ext, double density, int batches = 1) {
  std::vector<C4> s;
  for (int b = 0; b < batches; ++b)
    for (int32_t x = 0; x < ext[0]; ++x)
      for (int32_t y = 0; y < ext[1]; ++y)
        for (int32_t z = 0; z < ext[2]; ++z)
          if (rng.uniform_double() < density) s.push_back({lo[0] + b, lo[1] + x, lo[2] + y, lo[3] + z});
  if (s.empty()) s.push_back({lo[0], lo[1], lo[2], lo[3]});
  std::sort(s.begin(), s.end());
  return s;
}

inline sparse::KeyTensor keys_of(const std::vector<C4>& s) {
  sparse::KeyTensor k = sparse::KeyTensor::empty({static_cast<int64_t>(s.size())});
  for (size_t i = 0; i < s.size(); ++i) k[static_cast<int64_t>(i)] = sparse::pack_key(s[i][0], s[i][1], s[i][2], s[i][3]);
  return k;
}

inline std::map<C4, int32_t> index_of(const std::vector<C4>& s) {
  std::map<C4, int32_t> m;
  for (size_t i = 0; i < s.size(); ++i) m[s[i]] = static_cast<int32_t>(i);
  return m;
}

// Triplets (in, out, offset) of the 3x3x3 submanifold rule: out site o reads in site i at
// c_i = c_o + d_k, k = (dx+1)*9 + (dy+1)*3 + (dz+1).
inline std::set<std::array<int64_t, 3>> brute_subm(const std::vector<C4>& s) {
  auto idx = index_of(s);
  std::set<std::array<int64_t, 3>> r;
  for (size_t o = 0; o < s.size(); ++o)
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          auto it = idx.find({s[o][0], s[o][1] + dx, s[o][2] + dy, s[o][3] + dz});
          if (it != idx.end())
            r.insert({it->second, static_cast<int64_t>(o), (dx + 1) * 9 + (dy + 1) * 3 + (dz + 1)});
        }
  return r;
}

inline int32_t floor_div2(int32_t v) { return v >= 0 ? v / 2 : -((-v + 1) / 2); }

// Parents floor(c / 2), sorted unique, and triplets (child, parent, offset o = px*4+py*2+pz).
inline std::vector<C4> brute_parents(const std::vector<C4>& s) {
  std::set<C4> p;
  for (auto& c : s) p.insert({c[0], floor_div2(c[1]), floor_div2(c[2]), floor_div2(c[3])});
  return {p.begin(), p.end()};
}
inline std::set<std::array<int64_t, 3>> brute_down(const std::vector<C4>& s, const std::vector<C4>& parents) {
  auto pidx = index_of(parents);
  std::set<std::array<int64_t, 3>> r;
  for (size_t i = 0; i < s.size(); ++i) {
    C4 p{s[i][0], floor_div2(s[i][1]), floor_div2(s[i][2]), floor_div2(s[i][3])};
    int o = (s[i][1] - 2 * p[1]) * 4 + (s[i][2] - 2 * p[2]) * 2 + (s[i][3] - 2 * p[3]);
    r.insert({static_cast<int64_t>(i), pidx.at(p), o});
  }
  return r;
}

}  // namespace comac::test
