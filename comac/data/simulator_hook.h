// How a Stream reaches the simulator without linking it: the simulator lives in comac_sim
// (Embree) and plugs in here when comac::data::sim::register_simulator() is called, so an
// embedder who streams SemanticKITTI folders, or none at all, links no ray tracer.
#pragma once
#include <cstdint>
#include <memory>
#include <string>

#include "comac/data/classes.h"
#include "comac/data/frame.h"
#include "comac/data/geometry/camera_calib.h"
#include "comac/data/stream_config.h"

namespace comac::data {

// One simulated sequence, as the Stream plays it.
class SimulatedSequence {
 public:
  virtual ~SimulatedSequence() = default;
  virtual void render(int64_t index, Frame& out) = 0;
  virtual const Calib& calib() const = 0;
};

struct SimulatorHooks {
  std::unique_ptr<SimulatedSequence> (*make)(const SequenceSpec& spec, int64_t width, int64_t height,
                                             const ClassSet& classes) = nullptr;
  std::string (*embree_isa)() = nullptr;  // the ISA it traces with (results record it)
};

void set_simulator(SimulatorHooks hooks);
// The simulator's sequence; without one registered, a comac::Error naming `stream`, the
// sequence and the library to link.
std::unique_ptr<SimulatedSequence> make_simulated_sequence(const SequenceSpec& spec, int64_t width, int64_t height,
                                                           const ClassSet& classes, const std::string& stream);
// The registered simulator's Embree ISA; "none" without one.
std::string simulator_embree_isa();

}  // namespace comac::data
