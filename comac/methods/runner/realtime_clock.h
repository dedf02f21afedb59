// The sensor-rate protocol (comac adapt --realtime HZ): frames arrive every 1/HZ s whether or
// not the method is ready. A frame is adapted on (Method::step) only if the method's previous
// work has finished when it arrives; otherwise it is only predicted (Method::predict), after
// that work ends. Its latency is the time from its arrival to its labels: a synchronous method
// delivers them when its step or predict returns. Time is virtual: each frame's cost is either
// measured (the wall clock) or taken from a recorded cost profile, which makes the run the
// same on any machine for a given profile.
#pragma once
#include <cstdint>
#include <vector>

#include "comac/util/json.h"

namespace comac::methods {

// The nearest-rank q-quantile of `values` (0 for none): latencies' p50 / p99, median costs.
double nearest_rank(std::vector<double> values, double q);

// The sensor-rate block of a result: hz, frames, adapted frames and share, latency p50 / p99 /
// max (nearest rank).
json::Value realtime_summary(double hz, int64_t frames, int64_t adapted, const std::vector<double>& latency_ms);

// A method's per-frame costs, milliseconds: predict only, and a full adaptation step.
struct FrameCosts {
  double predict_ms = 0, step_ms = 0;
  static FrameCosts from_json(const json::Value& v, const std::string& where);
  json::Value to_json() const;
};

class RealtimeClock {
 public:
  explicit RealtimeClock(double hz);
  // Frame i has arrived: does the method adapt on it (its previous work is done)?
  bool adapt_next() const { return free_at_ms_ <= arrival_ms(); }
  // The frame took `cost_ms` (its step's or its prediction's); advances to the next frame.
  void finish(bool adapted, double cost_ms);

  double period_ms() const { return period_ms_; }
  int64_t frames() const { return frames_; }
  int64_t adapted() const { return adapted_; }
  const std::vector<double>& latencies_ms() const { return latency_ms_; }
  double latency_quantile(double q) const;  // nearest rank, of the frames so far
  json::Value to_json() const;              // hz, frames, adapted share, latency p50 / p99 / max

 private:
  double arrival_ms() const { return static_cast<double>(frames_) * period_ms_; }
  double period_ms_;
  double free_at_ms_ = 0;
  int64_t frames_ = 0, adapted_ = 0;
  std::vector<double> latency_ms_;
};

}  // namespace comac::methods
