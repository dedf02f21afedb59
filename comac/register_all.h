// For users of the everything target comac::comac: registers the parts the core library
// cannot reach by itself, LAME's CHOLMOD path (comac::lame) and the simulator (comac::sim).
// The command-line tool calls it first; an embedder of comac::comac calls it once at start.
#pragma once
#include "comac/data/sim/register_simulator.h"
#include "comac/methods/lame/register_lame.h"

namespace comac {
inline void register_all() {
  methods::register_lame();
  data::sim::register_simulator();
}
}  // namespace comac
