#pragma once
#include "comac/util/json.h"

namespace comac {
const char* version();  // "0.1.0"

// The HEAD commit of the source tree this binary was built from (40 hex digits), or "unknown"
// (no git, or not a repository); and whether the code under it (the libraries, the tool and
// their CMake files) differed from that commit at build time. Every results file records them.
const char* build_commit();
bool build_source_modified();

// What a result depends on beyond its inputs, written into every results JSON: comac's
// version, the -march of the build ("native" or the portable one), the SIMD level that
// resolved to on the building host, and the Embree ISA the simulator traced with ("none"
// without comac::sim). Results are the same bits at any thread count but not across SIMD
// levels or Embree ISAs. Also the build's source_modified flag (build_source_modified()).
json::Value build_json();
}  // namespace comac
