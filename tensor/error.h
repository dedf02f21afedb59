// comac::Error: the one exception type for bad input and misuse. Messages say what and where.
#pragma once
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace comac {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// str(a, b, c): concatenates anything with an operator<<, for error messages.
template <class... Args>
std::string str(Args&&... args) {
  std::ostringstream os;
  (os << ... << std::forward<Args>(args));
  return os.str();
}

[[noreturn]] void throw_error(const std::string& message);

}  // namespace comac

// COMAC_CHECK(cond, parts...): throws comac::Error(str(parts...)) when cond is false.
#define COMAC_CHECK(cond, ...)                                  \
  do {                                                          \
    if (!(cond)) ::comac::throw_error(::comac::str(__VA_ARGS__)); \
  } while (0)
