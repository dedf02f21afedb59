// RDumb's reset (Press et al., NeurIPS 2023), beyond the paper: back to the source model every
// `every` frames whatever the model does, the simple baseline a drift guard has to beat.
#pragma once
#include <cstdint>
#include <vector>

namespace comac::methods {

// True when `every` frames (> 0; 0 or less: off) have passed since the last reset of any kind
// (`resets`: the frame counts after which the method was reset) or since the start, `frames`
// done so far. Kept stateless so that a resumed run needs nothing beyond its resets.
inline bool periodic_reset_due(int64_t every, int64_t frames, const std::vector<int64_t>& resets) {
  if (every <= 0) return false;
  const int64_t last = resets.empty() ? 0 : resets.back();
  return frames - last >= every;
}

// The seed of a run's n-th rebuilt method (n >= 1), from the run's seed: comac adapt's guards
// and comac soak's draw them alike, so a soak's reset gives the method an adapt run's would.
inline uint64_t rebuild_seed(uint64_t run_seed, int64_t n) { return run_seed + 1000003 * static_cast<uint64_t>(n); }

}  // namespace comac::methods
