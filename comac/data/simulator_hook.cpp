#include "comac/data/simulator_hook.h"

#include <atomic>

#include "tensor/error.h"

namespace comac::data {

namespace {
// Function pointers, set once at start-up; atomics so a late registration is no data race.
std::atomic<decltype(SimulatorHooks::make)> g_make{nullptr};
std::atomic<decltype(SimulatorHooks::embree_isa)> g_isa{nullptr};
}  // namespace

void set_simulator(SimulatorHooks hooks) {
  COMAC_CHECK(hooks.make && hooks.embree_isa, "set_simulator: the hooks are incomplete");
  g_make = hooks.make;
  g_isa = hooks.embree_isa;
}

std::unique_ptr<SimulatedSequence> make_simulated_sequence(const SequenceSpec& spec, int64_t width, int64_t height,
                                                           const ClassSet& classes, const std::string& stream) {
  auto make = g_make.load();
  COMAC_CHECK(make, "stream ", stream, ", sequence ", spec.name,
              ": a simulated sequence (no path=) needs the simulator, which is not in the libraries linked: "
              "link comac::sim (Embree) and call comac::data::sim::register_simulator()");
  return make(spec, width, height, classes);
}

std::string simulator_embree_isa() {
  auto isa = g_isa.load();
  return isa ? isa() : "none";
}

}  // namespace comac::data
