#include "comac/data/kitti/number_line.h"

#include <algorithm>
#include <cerrno>
#include <cstddef>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "tensor/error.h"

namespace comac::data::kitti {

namespace {
// Up to 20 characters of the offending text, within its line and before any NUL byte.
std::string quoted(const char* p, const char* end) {
  return std::string(p, strnlen(p, static_cast<size_t>(std::min<std::ptrdiff_t>(end - p, 20))));
}
}  // namespace

std::vector<double> parse_number_line(const char* p, const char* end, const std::string& where) {
  std::vector<double> vals;
  while (true) {
    while (p < end && (*p == ' ' || *p == '\t' || *p == '\r')) ++p;
    if (p == end) break;
    char* stop = nullptr;
    errno = 0;
    double v = std::strtod(p, &stop);
    COMAC_CHECK(stop != p && errno != ERANGE && std::isfinite(v), where, ": '", quoted(p, end),
                "' is not a finite number");
    vals.push_back(v);
    p = stop;
  }
  return vals;
}

}  // namespace comac::data::kitti
