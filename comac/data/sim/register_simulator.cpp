#include "comac/data/sim/register_simulator.h"

#include "comac/data/sim/scene.h"
#include "comac/data/sim/simulator.h"
#include "comac/data/simulator_hook.h"

namespace comac::data::sim {

void register_simulator() {
  set_simulator({[](const SequenceSpec& spec, int64_t width, int64_t height,
                    const ClassSet& classes) -> std::unique_ptr<SimulatedSequence> {
                   return std::make_unique<SequenceSimulator>(spec, width, height, classes);
                 },
                 [] { return embree_isa(); }});
}

}  // namespace comac::data::sim
