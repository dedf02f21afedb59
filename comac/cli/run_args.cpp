#include "comac/cli/run_args.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "comac/cli/adapt_common.h"
#include "comac/cli/progress.h"
#include "comac/methods/method.h"
#include "comac/methods/runner/periodic_reset.h"
#include "comac/methods/run_settings.h"
#include "tensor/error.h"

namespace comac::cli {

bool parse_collapse_guard(const std::string& text, methods::RunOptions& options) {
  if (text == "off") return false;
  const size_t colon = text.find(':');
  const std::string f = colon == std::string::npos ? "" : text.substr(0, colon),
                    n = colon == std::string::npos ? "" : text.substr(colon + 1);
  char *end_f = nullptr, *end_n = nullptr;
  errno = 0;
  const double fraction = std::strtod(f.c_str(), &end_f);
  const long long frames = std::strtoll(n.c_str(), &end_n, 10);
  COMAC_CHECK(!f.empty() && !n.empty() && *end_f == '\0' && *end_n == '\0' && errno == 0, "--collapse-guard '", text,
              "', expected FRACTION:FRAMES (e.g. 0.95:20) or off");
  COMAC_CHECK(fraction > 0 && fraction <= 1 && frames >= 1, "--collapse-guard '", text,
              "': the fraction must be in (0, 1], the frames >= 1");
  options.collapse_fraction = fraction;
  options.collapse_frames = frames;
  return true;
}

RunArgs read_run_args(const Args& args, const std::string& command) {
  RunArgs r;
  const std::string c = "comac " + command + ": ";
  auto text = [&](const char* name) { return args.declared(name) ? args.get(name) : std::string(); };
  auto flag = [&](const char* name) { return args.declared(name) && args.flag_set(name); };
  methods::RunOptions& o = r.options;
  o.e_test = flag("etest");
  o.diagnostics = flag("diagnostics");
  o.realtime_hz = args.declared("realtime") ? args.get_double("realtime") : 0;
  COMAC_CHECK(o.realtime_hz >= 0, c, "--realtime ", o.realtime_hz, ", expected a rate in Hz (0: off)");
  COMAC_CHECK(text("cost-profile").empty() || o.realtime_hz > 0, c, "--cost-profile needs --realtime HZ");
  o.async = flag("async");
  COMAC_CHECK(!o.async || o.realtime_hz > 0, c, "--async needs --realtime HZ");
  COMAC_CHECK(text("schedule").empty() || o.async, c, "--schedule needs --async");
  COMAC_CHECK(text("schedule").empty() || text("cost-profile").empty(),
              c, "--schedule and --cost-profile both decide the schedule; give one");
  // The asynchronous mode has no collapse guard (the copies would need resetting too).
  COMAC_CHECK(!o.async || !args.declared("collapse-guard") || !args.has("collapse-guard") ||
                  args.get("collapse-guard") == "off",
              c, "--async runs without the collapse guard; drop --collapse-guard or give off");
  if (o.async)
    r.collapse_guard = false;
  else if (args.declared("collapse-guard"))
    r.collapse_guard = parse_collapse_guard(args.get("collapse-guard"), o);
  if (args.declared("reset-every")) o.reset_every = args.get_int("reset-every");
  COMAC_CHECK(o.reset_every >= 0, c, "--reset-every ", o.reset_every, ", expected frames (0: off)");
  const std::string drift = args.declared("drift-guard") ? args.get("drift-guard") : "off";
  if (drift != "off") {
    const size_t colon = drift.find(':');
    char* end_e = nullptr;
    char* end_d = nullptr;
    const std::string e = colon == std::string::npos ? "" : drift.substr(0, colon);
    const std::string d = colon == std::string::npos ? "" : drift.substr(colon + 1);
    const long long every = std::strtoll(e.c_str(), &end_e, 10);
    const double drop = std::strtod(d.c_str(), &end_d);
    COMAC_CHECK(!e.empty() && !d.empty() && *end_e == '\0' && *end_d == '\0' && every >= 1 && std::isfinite(drop) &&
                    drop > 0,
                c, "--drift-guard '", drift, "', expected EVERY:DROP (EVERY >= 1 frames, DROP > 0; e.g. 5:0.02) or off");
    o.drift.check_every = every;
    o.drift.drop = drop;
  }
  COMAC_CHECK(!o.async || (o.reset_every == 0 && drift == "off"), c,
              "--async runs without --reset-every and --drift-guard");
  r.identity.reset_every = o.reset_every;
  r.identity.drift_guard = drift;
  r.state_root = text("state");
  if (args.declared("state-every")) o.state_every = args.get_int("state-every");
  if (!text("cost-profile").empty()) r.cost_profiles = read_cost_profile(text("cost-profile"));
  if (!text("schedule").empty()) r.schedules = read_async_schedules(text("schedule"));
  return r;
}

void check_run_settings(const json::Value& adapt, const std::vector<std::pair<std::string, std::string>>& runs) {
  // One check per --set text, over the methods that run with it (their names in the errors).
  std::vector<std::pair<std::string, std::vector<std::string>>> by_set;
  for (const auto& run : runs) {
    const std::string& method = run.first;
    const std::string& set = run.second;
    auto it = std::find_if(by_set.begin(), by_set.end(), [&](const auto& b) { return b.first == set; });
    if (it == by_set.end()) it = by_set.insert(by_set.end(), {set, {}});
    if (std::find(it->second.begin(), it->second.end(), method) == it->second.end()) it->second.push_back(method);
  }
  for (const auto& [set, methods] : by_set) methods::resolve_run_settings(adapt, set, "--set", methods);
}

methods::RunResult run_with_progress(
    const std::string& method, const models::SourceModel& source, data::Stream& stream, uint64_t seed,
    const RunArgs& run, const std::function<void(const data::Frame&, const methods::FrameResult&)>& on_frame) {
  const json::Value settings = models::method_adapt_settings(source.preset, method);
  std::unique_ptr<methods::Method> m = methods::make_method(method, source, settings, seed);
  int64_t rebuilds = 0;
  std::unique_ptr<Progress> bar;
  methods::RunOptions opt = run.options;
  opt.on_frame = on_frame;
  opt.identity = run.identity;
  opt.identity.method = method;
  if (!run.state_root.empty()) opt.state_dir = run.state_root + "/" + method;
  if (opt.realtime_hz > 0 && !run.cost_profiles.is_null()) {
    COMAC_CHECK(run.cost_profiles.has(method), "--cost-profile: no costs for method '", method, "'");
    opt.use_cost_profile = true;
    opt.cost_profile = methods::FrameCosts::from_json(run.cost_profiles.at(method), "--cost-profile " + method);
  }
  if (opt.async) {
    opt.make_copy = [&]() { return methods::make_method(method, source, settings, seed); };
    if (!run.schedules.is_null()) {
      COMAC_CHECK(run.schedules.has(method), "--schedule: no schedule for method '", method, "'");
      opt.use_schedule = true;
      opt.schedule = methods::AsyncSchedule::from_json(run.schedules.at(method), "--schedule " + method);
    }
  }
  opt.log = [](const std::string& msg) { std::printf("%s\n", msg.c_str()); };
  const auto rebuild = [&]() {
    return methods::make_method(method, source, settings, methods::rebuild_seed(seed, ++rebuilds));
  };
  if (run.collapse_guard) opt.rebuild = rebuild;
  if (opt.drift.check_every > 0)
    opt.make_reference = [&]() { return methods::make_method(method, source, settings, seed); };
  if ((opt.reset_every > 0 || opt.drift.check_every > 0) && !opt.rebuild) {
    opt.collapse_frames = 0;  // rebuild is there for the guards, the collapse guard stays off
    opt.rebuild = rebuild;
  }
  opt.progress = [&](const methods::RunProgress& p) {
    char s[128];
    std::snprintf(s, sizeof s, "mIoU %.1f  %s/frame", 100 * p.running_miou, format_ms(p.ms_per_frame).c_str());
    if (p.sequence_done) {
      if (bar) bar->finish(s);
      bar.reset();
      return;
    }
    if (!bar) bar = std::make_unique<Progress>(method + " " + p.sequence, p.sequence_frames);
    bar->update(p.frame_in_sequence, s);
  };
  stream.rewind();
  methods::RunResult r = methods::run_method(m, stream, opt);
  if (!r.resets.empty())
    std::printf("%s: %s reset it %zu times\n", method.c_str(),
                opt.reset_every > 0 || opt.drift.check_every > 0 ? "the guards" : "the collapse guard", r.resets.size());
  return r;
}

}  // namespace comac::cli
