// MapCache: the sites of every level of one frame and their kernel maps, keyed by
// (level, kernel, stride), each built on first use and then shared by every layer of the
// frame, forward and backward. Level 0 is given (reset); level l+1 is the down-sampling of
// level l. Maps hand out IntTensor handles, so an op that keeps one for its backward keeps it
// alive even after the cache moved on to the next frame. The hash tables are kept across
// frames (clear() keeps their slots), so a warm frame loop touches no fresh pages.
#pragma once
#include <chrono>
#include <cstdint>

#include "sparse_conv/kernel_map.h"

namespace comac::sparse {

class MapCache {
 public:
  static constexpr int kMaxLevels = 16;
  MapCache() = default;
  MapCache(const MapCache&) = delete;  // it owns its tables (see CoordHashTable)
  MapCache& operator=(const MapCache&) = delete;

  // A new frame: level 0 = keys (unique, ascending; checked). When `filled` holds exactly
  // keys[i] -> i (the voxelizer's table) it is swapped in instead of being rebuilt.
  void reset(const KeyTensor& keys, CoordHashTable* filled = nullptr);

  int64_t num_sites(int level);
  const KeyTensor& keys(int level);
  const CoordHashTable& table(int level);
  // The map of (level, kernel, stride): (3, 1) submanifold, (2, 2) down-sampling to level + 1.
  const SubmMap& subm(int level);
  const DownMap& down(int level);
  bool has_frame() const { return levels_ > 0; }
  // Exchanges the frames (sites, tables, maps) of two caches; each keeps its build counters
  // and clock. Two networks on the same cloud share one frame's maps this way, and the buffers
  // handed back are reused by the giver's next frame.
  void swap_frame(MapCache& o) noexcept;

  // How many times each map was built since construction (tests: once per frame and level).
  struct Builds {
    int64_t subm = 0, down = 0, table = 0;
  };
  Builds builds(int level) const;
  uint64_t frame() const { return frame_; }
  // Wall-clock milliseconds spent building hash tables and maps since construction (the
  // per-frame cost tables report the difference across a frame as the kernel-map stage).
  double build_ms() const { return build_ms_; }

 private:
  struct Level {
    KeyTensor keys;
    CoordHashTable table;
    bool table_ok = false, subm_ok = false, down_ok = false;
    SubmMap subm;
    DownMap down;
    Builds builds;
  };
  Level& level(int l);  // materialises levels up to l
  Level levels_data_[kMaxLevels];
  int levels_ = 0;
  uint64_t frame_ = 0;
  double build_ms_ = 0.0;
  // Adds the lifetime of the scope to build_ms_.
  struct BuildClock {
    double& total;
    std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
    ~BuildClock() { total += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count(); }
  };
};

}  // namespace comac::sparse
