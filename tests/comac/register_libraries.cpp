// This executable links every comac library (comac_lib): register LAME and the simulator
// before main. An object file of the executable itself, so the linker keeps this initialiser.
#include "comac/register_all.h"

namespace {
const bool registered = (comac::register_all(), true);
}  // namespace
