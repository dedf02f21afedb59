// The per-frame pieces every run loop shares (synchronous or asynchronous): a timed step or
// prediction inside the thread's memory bracket, scoring a prediction into its sequence and
// the curve, and a frame's diagnostics into their series.
#pragma once
#include "comac/methods/runner.h"

namespace comac::methods {

// The method's step on a frame (or, `adapt` false, its prediction only), timed, inside the
// frame bracket of the calling thread's storage pool, its tape reset after; milliseconds.
double timed_frame(Method& method, const data::Frame& f, FrameResult& fr, bool adapt = true);
// Scores a frame's prediction into its sequence (and the method's pseudo-labels, when it
// makes them), and appends the frame's own xM mIoU to the curve. `one` is scratch.
void score_step(RunResult& res, const data::Frame& f, const FrameResult& fr, eval::ModalityScores& one);
// One frame's diagnostics into the run's series (each kept one entry per frame so far).
void record_diagnostics(RunResult& res, const data::Frame& f, const FrameResult& fr);

}  // namespace comac::methods
