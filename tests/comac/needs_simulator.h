// Tests whose frames come from a simulated stream (the run loops over a Stream: the guards, the
// asynchronous and real-time runs, pre-training) skip, saying so, in a build without the
// simulator (COMAC_WITH_SIM=OFF, the device build); what they test of the core runs there in the
// tests on generated frames.
#pragma once
#include <gtest/gtest.h>

#include "comac/data/simulator_hook.h"

#define COMAC_SKIP_WITHOUT_SIMULATOR()                                                                   \
  do {                                                                                                \
    if (::comac::data::simulator_embree_isa() == "none")                                              \
      GTEST_SKIP() << "needs the simulator's frames; this build has none (COMAC_WITH_SIM=OFF)";        \
  } while (0)
