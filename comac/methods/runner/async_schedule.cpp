#include "comac/methods/runner/async_schedule.h"

#include <algorithm>
#include <cmath>

#include "tensor/error.h"

namespace comac::methods {

void AsyncSchedule::check(int64_t frames, const std::string& where) const {
  COMAC_CHECK(static_cast<int64_t>(weights.size()) == frames, where, ": the schedule has weights for ", weights.size(),
              " frames; the stream has ", frames);
  for (size_t s = 0; s < step_frames.size(); ++s) {
    COMAC_CHECK(step_frames[s] >= 0 && step_frames[s] < frames, where, ": step ", s, " is on frame ", step_frames[s],
                ", outside the stream's ", frames, " frames");
    COMAC_CHECK(s == 0 || step_frames[s] > step_frames[s - 1], where, ": step ", s, " is on frame ", step_frames[s],
                ", not after the previous step's frame ", step_frames[s - 1]);
  }
  size_t before = 0;  // steps on frames before frame i
  for (int64_t i = 0; i < frames; ++i) {
    while (before < step_frames.size() && step_frames[before] < i) ++before;
    COMAC_CHECK(weights[i] >= 0 && (i == 0 || weights[i] >= weights[i - 1]), where, ": frame ", i,
                " is predicted with the weights of ", weights[i], " steps, fewer than frame ", i - 1, "'s");
    COMAC_CHECK(weights[i] <= static_cast<int64_t>(before), where, ": frame ", i, " is predicted with the weights of ",
                weights[i], " steps, but only ", before, " steps are on earlier frames");
  }
}

json::Value AsyncSchedule::to_json() const {
  json::Value v = json::Value::object();
  json::Value s = json::Value::array(), w = json::Value::array();
  for (int64_t f : step_frames) s.push_back(f);
  for (int64_t n : weights) w.push_back(n);
  v["step_frames"] = s;
  v["weights"] = w;
  return v;
}

AsyncSchedule AsyncSchedule::from_json(const json::Value& v, const std::string& where) {
  json::ConfigReader r(v, where);
  AsyncSchedule a;
  for (const json::Value& f : r.value("step_frames").as_array(where + ": step_frames"))
    a.step_frames.push_back(f.as_int(where + ": step_frames"));
  for (const json::Value& n : r.value("weights").as_array(where + ": weights"))
    a.weights.push_back(n.as_int(where + ": weights"));
  r.finish();
  return a;
}

AsyncSchedule plan_async(const std::vector<int64_t>& sequence_frames, double hz, const FrameCosts& costs) {
  COMAC_CHECK(std::isfinite(hz) && hz > 0 && hz <= 1e6, "plan_async: rate ", hz, " Hz, expected (0, 1e6]");
  const double period = 1000.0 / hz;
  AsyncSchedule a;
  int64_t g0 = 0;  // the sequence's first frame in the stream
  for (const int64_t n : sequence_frames) {
    COMAC_CHECK(n >= 0, "plan_async: a sequence of ", n, " frames");
    // The predicting core: frame i is handed over and predicted from start[i].
    std::vector<double> start(static_cast<size_t>(n));
    double pred_end = 0;
    for (int64_t i = 0; i < n; ++i) {
      start[i] = std::max(static_cast<double>(i) * period, pred_end);
      pred_end = start[i] + costs.predict_ms;
      a.latency_ms.push_back(pred_end - static_cast<double>(i) * period);
    }
    // The adapting core: the newest frame handed by the time it is free, else the next one.
    std::vector<double> published;  // end of each of this sequence's steps
    double free_at = 0;
    int64_t last = -1;
    while (last + 1 < n) {
      int64_t k = last + 1;
      double t = std::max(free_at, start[k]);
      while (k + 1 < n && start[k + 1] <= t) ++k;
      a.step_frames.push_back(g0 + k);
      free_at = t + costs.step_ms;
      published.push_back(free_at);
      last = k;
    }
    // A prediction takes what was published when it starts.
    const int64_t before = static_cast<int64_t>(a.step_frames.size() - published.size());
    size_t done = 0;
    for (int64_t i = 0; i < n; ++i) {
      while (done < published.size() && published[done] <= start[i]) ++done;
      a.weights.push_back(before + static_cast<int64_t>(done));
    }
    g0 += n;
  }
  return a;
}

}  // namespace comac::methods
