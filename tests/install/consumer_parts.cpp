// A consumer of comac::sim and comac::lame without comac::comac: after their register calls
// a simulated stream gives frames and make_method knows "lame". Exit 0 when both hold.
#include <algorithm>
#include <cstdio>

#include "comac/data/sim/register_simulator.h"
#include "comac/data/stream.h"
#include "comac/methods/lame/register_lame.h"
#include "comac/methods/method.h"

int main() {
  comac::methods::register_lame();
  comac::data::sim::register_simulator();
  const auto names = comac::methods::method_names();
  const bool lame = std::find(names.begin(), names.end(), "lame") != names.end();
  comac::data::Stream stream(comac::data::builtin_stream("s2s"), {.frames = 1, .width = 64, .height = 40});
  comac::data::Frame frame;
  const bool simulated = stream.next(frame) && frame.num_points() > 0 && frame.width == 64 && frame.height == 40;
  std::printf("parts consumer: lame %s, simulated frame %s (%lld points)\n", lame ? "registered" : "MISSING",
              simulated ? "made" : "MISSING", static_cast<long long>(frame.num_points()));
  return lame && simulated ? 0 : 1;
}
