// The collapse guard of a run: the class histogram of each frame's xM prediction, and when one
// class has taken most points for too many frames in a row, the signal to rebuild the method.
#pragma once
#include <cstdint>

#include "comac/methods/method.h"

namespace comac::methods {

// The class histogram of a frame's xM prediction: the top class's share and the normalised
// entropy (0: one class, 1: uniform).
struct ClassSpread {
  double top = 0, entropy = 1;
  int64_t points = 0;
};
ClassSpread class_spread(const FrameResult& fr);

class CollapseGuard {
 public:
  // Off when frames <= 0 or !on; frames with fewer than min_points points neither count nor
  // break a run.
  CollapseGuard(bool on, double fraction, int64_t frames, int64_t min_points)
      : on_(on && frames > 0), fraction_(fraction), frames_(frames), min_points_(min_points) {}
  // Counts a frame; when the method must be reset now, the length of the collapsed run (the
  // count then starts again), else 0.
  int64_t collapsed(const ClassSpread& s);
  int64_t run() const { return run_; }  // consecutive collapsed frames, for the run state
  void set_run(int64_t r) { run_ = r; }

 private:
  bool on_;
  double fraction_;
  int64_t frames_, min_points_, run_ = 0;
};

}  // namespace comac::methods
