#include "sparse_conv/map_cache.h"

#include <utility>

namespace comac::sparse {

void MapCache::reset(const KeyTensor& keys, CoordHashTable* filled) {
  check_ndim(keys, 1, "MapCache::reset keys");
  check_sorted_unique(keys.data(), keys.numel(), "MapCache::reset");
  for (int l = 0; l < kMaxLevels; ++l) {
    Level& L = levels_data_[l];
    L.table_ok = L.subm_ok = L.down_ok = false;
    L.keys = KeyTensor();
    L.subm.pairs = IntTensor();
    L.down.pairs = IntTensor();
  }
  Level& L0 = levels_data_[0];
  L0.keys = keys;
  if (filled) {
    COMAC_CHECK(filled->size() == keys.numel(), "MapCache::reset: the given table holds ", filled->size(),
                " keys for ", keys.numel(), " sites");
    L0.table.swap(*filled);
    L0.table_ok = true;
  }
  levels_ = 1;
  frame_++;
}

MapCache::Level& MapCache::level(int l) {
  COMAC_CHECK(levels_ > 0, "MapCache: no frame (call reset with the level-0 sites first)");
  COMAC_CHECK(l >= 0 && l < kMaxLevels, "MapCache: level ", l, " outside [0, ", kMaxLevels, ")");
  while (levels_ <= l) {
    BuildClock clock{build_ms_};
    Level& fine = levels_data_[levels_ - 1];
    Level& coarse = levels_data_[levels_];
    build_down_map(fine.down, coarse.keys, coarse.table, fine.keys.data(), fine.keys.numel());
    fine.down_ok = true;
    fine.builds.down++;
    coarse.table_ok = true;  // build_down_map filled it
    levels_++;
  }
  return levels_data_[l];
}

int64_t MapCache::num_sites(int l) { return level(l).keys.numel(); }
const KeyTensor& MapCache::keys(int l) { return level(l).keys; }

const CoordHashTable& MapCache::table(int l) {
  Level& L = level(l);
  if (!L.table_ok) {
    BuildClock clock{build_ms_};
    fill_table(L.table, L.keys.data(), L.keys.numel());
    L.table_ok = true;
    L.builds.table++;
  }
  return L.table;
}

const SubmMap& MapCache::subm(int l) {
  Level& L = level(l);
  if (!L.subm_ok) {
    BuildClock clock{build_ms_};
    build_subm_map(L.subm, L.keys.data(), L.keys.numel());
    L.subm_ok = true;
    L.builds.subm++;
  }
  return L.subm;
}

const DownMap& MapCache::down(int l) {
  level(l + 1);  // building level l+1 builds this map
  return levels_data_[l].down;
}

void MapCache::swap_frame(MapCache& o) noexcept {
  for (int l = 0; l < kMaxLevels; ++l) {
    Level &a = levels_data_[l], &b = o.levels_data_[l];
    std::swap(a.keys, b.keys);
    a.table.swap(b.table);
    std::swap(a.table_ok, b.table_ok);
    std::swap(a.subm_ok, b.subm_ok);
    std::swap(a.down_ok, b.down_ok);
    std::swap(a.subm, b.subm);
    std::swap(a.down, b.down);
  }
  std::swap(levels_, o.levels_);
  std::swap(frame_, o.frame_);
}

MapCache::Builds MapCache::builds(int l) const {
  COMAC_CHECK(l >= 0 && l < kMaxLevels, "MapCache: level ", l, " outside [0, ", kMaxLevels, ")");
  return levels_data_[l].builds;
}

}  // namespace comac::sparse
