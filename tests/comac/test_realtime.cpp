// The sensor-rate protocol: hand-computed timelines of the clock (a method slower than the
// period adapts on every other frame, a fast one on all), and a run driven by a cost profile
// that steps exactly on the frames the clock admits and predicts the others.
#include <gtest/gtest.h>

#include "comac/methods/runner.h"
#include "comac/methods/runner/realtime_clock.h"
#include "tests/comac/needs_simulator.h"
#include "tests/comac/method_fixtures.h"
#include "tests/support/error_text.h"

using namespace comac;
using namespace comac::methods;

TEST(RealtimeClock, ASlowStepAdaptsOnEveryOtherFrameAndDelaysTheNext) {
  // 10 Hz (100 ms); a step costs 150 ms, a prediction 20. Frame 0 at 0: adapt, done at 150.
  // Frame 1 at 100: busy, predicted 150..170 (latency 70). Frame 2 at 200: free, adapt,
  // done at 350 (150). Frame 3 at 300: predicted 350..370 (70). And so on.
  RealtimeClock c(10);
  std::vector<bool> adapted;
  for (int i = 0; i < 6; ++i) {
    const bool a = c.adapt_next();
    adapted.push_back(a);
    c.finish(a, a ? 150 : 20);
  }
  EXPECT_EQ(adapted, (std::vector<bool>{true, false, true, false, true, false}));
  EXPECT_EQ(c.latencies_ms(), (std::vector<double>{150, 70, 150, 70, 150, 70}));
  EXPECT_EQ(c.adapted(), 3);
  EXPECT_EQ(c.latency_quantile(0.5), 70);
  EXPECT_EQ(c.latency_quantile(0.99), 150);
  const json::Value j = c.to_json();
  EXPECT_EQ(j.at("adapted_share").as_number(), 0.5);
  EXPECT_EQ(j.at("hz").as_number(), 10);
}

TEST(RealtimeClock, AFastStepAdaptsOnEveryFrameAndAHugeOneFallsBehind) {
  RealtimeClock fast(10);
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(fast.adapt_next());
    fast.finish(true, 60);
  }
  EXPECT_EQ(fast.latency_quantile(0.99), 60);
  // A step of 1 s at 10 Hz, predictions of 150 ms (slower than the period too): the backlog of
  // predictions grows by 50 ms a frame after the step.
  RealtimeClock slow(10);
  slow.finish(slow.adapt_next(), 1000);  // frame 0: 0..1000
  for (int i = 1; i < 4; ++i) {
    ASSERT_FALSE(slow.adapt_next());
    slow.finish(false, 150);
  }
  // frame 1 (at 100): 1000..1150 -> 1050; frame 2 (200): 1150..1300 -> 1100; frame 3: 1150.
  EXPECT_EQ(slow.latencies_ms(), (std::vector<double>{1000, 1050, 1100, 1150}));
  EXPECT_NE(test::error_text([] { RealtimeClock bad(0); }).find("rate"), std::string::npos);
  EXPECT_NE(test::error_text([] { FrameCosts::from_json(json::parse(R"({"predict_ms": -1, "step_ms": 2})"), "p"); })
                .find("predict_ms"),
            std::string::npos);
}

namespace {
class CountingMethod : public test::UniformMethod {
 public:
  FrameResult step(const data::Frame& f) override {
    steps++;
    return predict(f);
  }
  int64_t steps = 0;
};
}  // namespace

TEST(RealtimeRun, AProfileDecidesWhichFramesAreAdaptedOn) {
  COMAC_SKIP_WITHOUT_SIMULATOR();
  CountingMethod m;
  data::Stream stream = test::tiny_stream(6);
  RunOptions opt;
  opt.realtime_hz = 10;
  opt.use_cost_profile = true;
  opt.cost_profile = {.predict_ms = 20, .step_ms = 150};
  RunResult r = run_method(m, stream, opt);
  EXPECT_EQ(r.frames, 6);
  EXPECT_EQ(m.steps, 3);  // the timeline above: every other frame
  EXPECT_EQ(r.realtime.at("adapted_frames").as_int(), 3);
  EXPECT_EQ(r.realtime.at("latency_p99_ms").as_number(), 150);
  EXPECT_EQ(r.realtime.at("clock").as_string(), "profile");
  // Off: every frame is a step.
  CountingMethod all;
  data::Stream s2 = test::tiny_stream(4);
  RunResult r2 = run_method(all, s2);
  EXPECT_EQ(all.steps, 4);
  EXPECT_TRUE(r2.realtime.is_null());
}
