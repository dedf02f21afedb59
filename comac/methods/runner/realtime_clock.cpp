#include "comac/methods/runner/realtime_clock.h"

#include <algorithm>
#include <cmath>

#include "tensor/error.h"

namespace comac::methods {

FrameCosts FrameCosts::from_json(const json::Value& v, const std::string& where) {
  json::ConfigReader r(v, where);
  FrameCosts c;
  c.predict_ms = r.number("predict_ms");
  c.step_ms = r.number("step_ms");
  r.finish();
  COMAC_CHECK(std::isfinite(c.predict_ms) && c.predict_ms >= 0 && std::isfinite(c.step_ms) && c.step_ms >= 0, where,
              ": predict_ms ", c.predict_ms, " and step_ms ", c.step_ms, " must be finite and >= 0");
  return c;
}

json::Value FrameCosts::to_json() const {
  json::Value v = json::Value::object();
  v["predict_ms"] = predict_ms;
  v["step_ms"] = step_ms;
  return v;
}

RealtimeClock::RealtimeClock(double hz) : period_ms_(1000.0 / hz) {
  COMAC_CHECK(std::isfinite(hz) && hz > 0 && hz <= 1e6, "realtime: rate ", hz, " Hz, expected (0, 1e6]");
}

void RealtimeClock::finish(bool adapted, double cost_ms) {
  COMAC_CHECK(std::isfinite(cost_ms) && cost_ms >= 0, "realtime: frame cost ", cost_ms, " ms");
  const double arrival = arrival_ms();
  const double start = std::max(arrival, free_at_ms_);
  free_at_ms_ = start + cost_ms;
  latency_ms_.push_back(free_at_ms_ - arrival);
  adapted_ += adapted;
  frames_++;
}

double nearest_rank(std::vector<double> values, double q) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const size_t rank = static_cast<size_t>(std::ceil(q * static_cast<double>(values.size())));
  return values[std::min(values.size() - 1, rank == 0 ? 0 : rank - 1)];
}

double RealtimeClock::latency_quantile(double q) const { return nearest_rank(latency_ms_, q); }

json::Value realtime_summary(double hz, int64_t frames, int64_t adapted, const std::vector<double>& latency_ms) {
  json::Value v = json::Value::object();
  v["hz"] = hz;
  v["frames"] = frames;
  v["adapted_frames"] = adapted;
  v["adapted_share"] = frames ? static_cast<double>(adapted) / static_cast<double>(frames) : 0.0;
  v["latency_p50_ms"] = nearest_rank(latency_ms, 0.5);
  v["latency_p99_ms"] = nearest_rank(latency_ms, 0.99);
  v["latency_max_ms"] = latency_ms.empty() ? 0.0 : *std::max_element(latency_ms.begin(), latency_ms.end());
  return v;
}

json::Value RealtimeClock::to_json() const { return realtime_summary(1000.0 / period_ms_, frames_, adapted_, latency_ms_); }

}  // namespace comac::methods
