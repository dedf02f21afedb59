#include "comac/version.h"

namespace comac {
const char* version() {
#ifdef COMAC_VERSION
  return COMAC_VERSION;
#else
  return "unknown";
#endif
}
}  // namespace comac
