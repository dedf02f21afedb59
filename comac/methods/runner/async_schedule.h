// The asynchronous mode's schedule (runner/async_runner.h): which frames the adapting thread
// steps on and, for each frame, how many of those steps the weights it was predicted with had
// seen. A run on the wall clock records the schedule it happened to take; one can also be
// planned in virtual time from a cost profile. A run that follows a schedule gives the same
// bits as any other run of that schedule, threads or not: the schedule is all that timing
// decides.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "comac/methods/runner/realtime_clock.h"
#include "comac/util/json.h"

namespace comac::methods {

struct AsyncSchedule {
  std::vector<int64_t> step_frames;  // the frame (index in the stream) of each step, increasing
  std::vector<int64_t> weights;      // per frame: the steps behind the weights that predicted it
  std::vector<double> latency_ms;    // per frame, arrival to labels (planned; empty when recorded)

  // Causal: steps on increasing frames within [0, frames), weights non-decreasing, and no
  // prediction uses a step on its own frame or a later one (a frame is predicted before it
  // is adapted on, the one-pass protocol). A comac::Error naming `where` and the frame.
  void check(int64_t frames, const std::string& where) const;
  json::Value to_json() const;  // {"step_frames": [...], "weights": [...]}
  static AsyncSchedule from_json(const json::Value& v, const std::string& where);
};

// The schedule in virtual time. Each sequence is a drive: its frames arrive every 1000 / hz ms
// from its start. The predicting core takes the newest published weights, hands the frame to
// the adapting core and predicts it, on arrival or when its previous prediction ends, for
// costs.predict_ms. The adapting core, whenever free, steps on the newest frame handed to it
// that it has not stepped on (or waits for the next) for costs.step_ms, then publishes. At a
// sequence's end both cores finish what they hold before the next one starts.
AsyncSchedule plan_async(const std::vector<int64_t>& sequence_frames, double hz, const FrameCosts& costs);

}  // namespace comac::methods
