#pragma once
#include "comac/util/json.h"

namespace comac {
const char* version();  // "0.1.0"

// What a result depends on beyond its inputs, written into every results JSON: comac's
// version, the -march of the build ("native" or the portable one), the SIMD level that
// resolved to on the building host, and the Embree ISA the simulator traced with ("none"
// without comac::sim). Results are the same bits at any thread count but not across SIMD
// levels or Embree ISAs.
json::Value build_json();
}  // namespace comac
