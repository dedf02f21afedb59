#include "sparse_conv/coords.h"

namespace comac::sparse {

uint64_t pack_key(int64_t b, int64_t x, int64_t y, int64_t z) {
  COMAC_CHECK(b >= 0 && b <= kBatchMax, "pack_key: batch ", b, " outside [0, ", kBatchMax, "]");
  COMAC_CHECK(coord_in_range(x) && coord_in_range(y) && coord_in_range(z), "pack_key: coordinate (", x, ", ", y,
              ", ", z, ") of batch ", b, " outside the packing limits [", kCoordMin, ", ", kCoordMax, "]");
  return pack_key_unchecked(static_cast<int32_t>(b), static_cast<int32_t>(x), static_cast<int32_t>(y),
                            static_cast<int32_t>(z));
}

void check_sorted_unique(const uint64_t* keys, int64_t n, const char* what) {
  for (int64_t i = 1; i < n; ++i) {
    if (keys[i] > keys[i - 1]) continue;
    const Coord a = unpack_key(keys[i - 1]), c = unpack_key(keys[i]);
    COMAC_CHECK(false, what, ": sites must be unique and sorted; site ", i, " (", c.b, ": ", c.x, ", ", c.y, ", ", c.z,
                ") ", keys[i] == keys[i - 1] ? "repeats" : "comes before", " site ", i - 1, " (", a.b, ": ", a.x,
                ", ", a.y, ", ", a.z, ")");
  }
}

}  // namespace comac::sparse
