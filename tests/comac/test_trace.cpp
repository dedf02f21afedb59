// The per-frame trace: a run's Chrome trace-event file parses, holds one span per frame and
// every stage inside its frame's span, the side-by-side teacher jobs on a second thread, and
// counts (in the file too) the events beyond its limit instead of losing them silently.
#include <gtest/gtest.h>

#include <set>

#include "comac/methods/comac/comac_method.h"
#include "comac/methods/runner.h"
#include "comac/util/json.h"
#include "comac/util/trace.h"
#include "tensor/threads.h"
#include "tests/comac/needs_simulator.h"
#include "tests/comac/method_fixtures.h"
#include "tests/support/test_support.h"

using namespace comac;

TEST(Trace, EveryStageOfEveryFrameOnItsThread) {
  COMAC_SKIP_WITHOUT_SIMULATOR();
  const int threads_before = num_threads();
  set_num_threads(2);
  models::SourceModel src = test::tiny_source(3);
  methods::ComacSettings s;
  s.n_q = 32;
  s.n_enq = 8;
  s.resize = {0.5, 0.75};
  s.rotate = {90};
  s.teachers = methods::JobMode::On;  // the teacher forwards side by side, one thread each
  methods::ComacMethod m(src, s, 1);
  data::Stream stream = test::tiny_stream(3);
  trace::start();
  trace::name_thread("main");
  methods::RunResult r = methods::run_method(m, stream);
  trace::stop();
  const std::string path = test::temp_dir("trace") + "/t.json";
  EXPECT_EQ(trace::write(path), 0);
  set_num_threads(threads_before);

  const json::Value doc = json::parse_file(path);
  EXPECT_EQ(doc.at("otherData").at("dropped_events").as_number(), 0);
  struct Span {
    double b, e;
  };
  std::vector<Span> frames;
  std::vector<std::pair<std::string, Span>> stages;
  std::set<int64_t> tids;
  double event_flops = 0, event_bytes = 0;  // the stages' work, as their events carry it
  for (const json::Value& e : doc.at("traceEvents").as_array()) {
    if (e.at("ph").as_string() != "X") continue;
    const double ts = e.at("ts").as_number(), dur = e.at("dur").as_number();
    EXPECT_GE(ts, 0.0);
    EXPECT_GE(dur, 0.0);
    tids.insert(e.at("tid").as_int());
    if (e.at("name").as_string() == "frame") {
      frames.push_back({ts, ts + dur});
      EXPECT_EQ(e.at("args").at("sequence").as_string(), "day");
    } else {
      stages.push_back({e.at("name").as_string(), {ts, ts + dur}});
      event_flops += e.at("args").at("flops").as_number();
      event_bytes += e.at("args").at("bytes").as_number();
    }
  }
  ASSERT_EQ(static_cast<int64_t>(frames.size()), r.frames);
  EXPECT_GE(tids.size(), 2u) << "side-by-side jobs run on a second thread";
  std::set<std::string> names;
  for (const auto& [name, sp] : stages) {
    names.insert(name);
    bool inside = false;  // every stage happens within some frame's span (1 us of rounding)
    for (const Span& f : frames) inside |= sp.b >= f.b - 1 && sp.e <= f.e + 1;
    EXPECT_TRUE(inside) << name << " at " << sp.b;
  }
  for (const char* want : {"teacher 3D raw", "teacher 2D raw", "teacher 2D views", "iMPA + xMPF", "student forward",
                           "backward", "optimizer", "EMA"})
    EXPECT_TRUE(names.count(want)) << want;
  // Every stage's event carries the work its scope counted: summed, the run's stage totals.
  double timer_flops = 0, timer_bytes = 0;
  for (int i = 0; i < r.timer.size(); ++i)
    timer_flops += static_cast<double>(r.timer.stage(i).work.flops),
        timer_bytes += static_cast<double>(r.timer.stage(i).work.bytes);
  EXPECT_GT(timer_flops, 0);
  EXPECT_EQ(event_flops, timer_flops);
  EXPECT_EQ(event_bytes, timer_bytes);
}

TEST(Trace, EventsBeyondTheLimitAreCountedNotLost) {
  trace::start(5);
  for (int i = 0; i < 8; ++i) trace::complete("x", "test", i, i + 0.5);
  trace::stop();
  trace::complete("after stop", "test", 0, 1);  // off: not recorded, not counted
  const std::string path = test::temp_dir("trace-limit") + "/t.json";
  EXPECT_EQ(trace::write(path), 3);
  const json::Value doc = json::parse_file(path);
  EXPECT_EQ(doc.at("otherData").at("dropped_events").as_number(), 3);
  int64_t x = 0;
  for (const json::Value& e : doc.at("traceEvents").as_array()) x += e.at("ph").as_string() == "X";
  EXPECT_EQ(x, 5);
  EXPECT_THROW(trace::start(0), Error);
}
