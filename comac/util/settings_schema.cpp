#include "comac/util/settings_schema.h"

#include <cstdio>
#include <cstdlib>

namespace comac::settings {

std::string format_number(double v) {
  char b[32];
  for (int digits = 1; digits <= 17; ++digits) {  // the shortest that reads back exactly
    std::snprintf(b, sizeof b, "%.*g", digits, v);
    if (std::strtod(b, nullptr) == v) break;
  }
  return b;
}

std::string Range::text() const {
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (!has_lo && !has_hi) return "any";
  if (!has_hi) return std::string(lo_open ? "> " : ">= ") + format_number(lo);
  if (!has_lo) return std::string(hi_open ? "< " : "<= ") + format_number(hi);
  return std::string(lo_open ? "(" : "[") + format_number(lo) + ", " + format_number(hi) + (hi_open ? ")" : "]");
}

}  // namespace comac::settings
