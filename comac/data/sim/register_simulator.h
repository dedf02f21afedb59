// comac_sim's entry point: makes simulated sequences available to Stream (simulator_hook.h).
// Call it once before streaming a simulated benchmark (calling it again is harmless).
#pragma once

namespace comac::data::sim {
void register_simulator();
}  // namespace comac::data::sim
