#include "tensor/error.h"

namespace comac {
void throw_error(const std::string& message) { throw Error(message); }
}  // namespace comac
