#include "comac/version.h"

#include "comac/data/simulator_hook.h"
#include "tensor/threads.h"

namespace comac {
const char* version() {
#ifdef COMAC_VERSION
  return COMAC_VERSION;
#else
  return "unknown";
#endif
}

json::Value build_json() {
  json::Value b = json::Value::object();
  b["version"] = version();
  b["arch"] = build_arch();
  b["simd"] = build_simd();
  b["embree_isa"] = data::simulator_embree_isa();
  b["source_modified"] = build_source_modified();
  b["threads"] = static_cast<int64_t>(num_threads());
  return b;
}
}  // namespace comac
