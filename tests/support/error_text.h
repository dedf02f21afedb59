// error_text(f): the message of the comac::Error that f throws, or "(no error)", for tests
// that check what an error message names.
#pragma once
#include <functional>
#include <string>

#include "tensor/error.h"

namespace comac::test {

inline std::string error_text(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace comac::test
