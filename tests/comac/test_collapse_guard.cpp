#include <gtest/gtest.h>

#include <cmath>

#include "comac/data/kitti/semantic_kitti.h"
#include "comac/methods/method.h"
#include "comac/methods/runner.h"
#include "comac/methods/runner/collapse_guard.h"
#include "tests/comac/needs_simulator.h"
#include "tests/comac/method_fixtures.h"
#include "tests/support/test_support.h"

using namespace comac;

namespace {
// One small simulated sequence (night: hard for the source model) of n frames.
data::Stream tiny_stream(int64_t n) { return test::tiny_stream(n, "night", 7); }
}  // namespace

// An adversarial stream: every point of every frame at one place, a black image. Whatever the
// model, every point gets the same class: a collapse. The guard must see it after
// collapse_frames frames, rebuild the method from the source model, say so, and do it again
// while the stream stays degenerate.
TEST(CollapseGuard, AdversarialStreamTriggersResetsToTheSourceModel) {
  COMAC_SKIP_WITHOUT_SIMULATOR();
  const std::string dir = test::temp_dir("collapse");
  {
    data::Stream sim = tiny_stream(1);
    data::Frame f;
    ASSERT_TRUE(sim.next(f));
    ASSERT_GT(f.num_points(), 0);
    data::kitti::SemanticKittiWriter w(dir);
    for (int64_t i = 0; i < 12; ++i) {
      data::Frame g = f;
      g.sequence = "adv";
      g.index = i;
      g.image = Tensor::zeros(f.image.shape());
      g.points = f.points.clone();
      g.pixels = f.pixels.clone();
      for (int64_t p = 0; p < g.num_points(); ++p) {
        for (int j = 0; j < 4; ++j) g.points[p * 4 + j] = f.points[j];
        g.pixels[2 * p] = f.pixels[0];
        g.pixels[2 * p + 1] = f.pixels[1];
      }
      w.write(g, sim.current_calib(), data::s2s_classes());
    }
  }
  data::StreamConfig cfg = data::parse_stream_config(
      "stream adv\nclasses s2s\nimage 120x75\nsequence adv frames=12 path=" + dir + "/sequences/adv\n", "adv");
  data::Stream stream(cfg);
  models::SourceModel src = test::tiny_source(21);
  json::Value settings = json::parse(R"({"lr": 0.01})");
  methods::RunOptions opt;
  int64_t rebuilt = 0;
  opt.rebuild = [&] {
    ++rebuilt;
    return methods::make_method("tent", src, settings, 1);
  };
  opt.collapse_fraction = 0.95;
  opt.collapse_frames = 3;
  opt.collapse_min_points = 10;
  std::string messages;
  opt.log = [&](const std::string& m) { messages += m + "\n"; };
  std::unique_ptr<methods::Method> m = methods::make_method("tent", src, settings, 1);
  methods::RunResult r = methods::run_method(m, stream, opt);
  ASSERT_EQ(r.frames, 12);
  EXPECT_EQ(r.resets, (std::vector<int64_t>{3, 6, 9, 12}));
  EXPECT_EQ(rebuilt, 4);
  EXPECT_NE(messages.find("collapse guard"), std::string::npos) << messages;
  for (double e : r.frame_entropy) EXPECT_EQ(e, 0.0);
}

TEST(CollapseGuard, QuietOnAHealthyRun) {
  COMAC_SKIP_WITHOUT_SIMULATOR();
  models::SourceModel src = test::tiny_source(22);
  data::Stream stream = tiny_stream(12);
  methods::RunOptions opt;
  // Batch statistics keep the tiny model's predictions spread over several classes.
  const json::Value batch = json::parse(R"({"norm": "batch"})");
  opt.rebuild = [&] { return methods::make_method("source", src, batch, 1); };
  opt.collapse_frames = 3;
  std::unique_ptr<methods::Method> m = methods::make_method("source", src, batch, 1);
  methods::RunResult r = methods::run_method(m, stream, opt);
  EXPECT_TRUE(r.resets.empty());
}

// The guard's counting on hand-made spreads: a run of collapsed frames resets at exactly
// `frames`, a healthy frame breaks the run, a frame below min_points neither counts nor breaks,
// and a guard that is off never resets.
TEST(CollapseGuard, CountsRunsOfCollapsedFrames) {
  auto spread = [](double top, int64_t points) {
    methods::ClassSpread s;
    s.top = top;
    s.points = points;
    return s;
  };
  methods::CollapseGuard g(true, 0.9, 3, 100);
  EXPECT_EQ(g.collapsed(spread(0.95, 500)), 0);
  EXPECT_EQ(g.collapsed(spread(0.95, 500)), 0);
  EXPECT_EQ(g.collapsed(spread(0.99, 10)), 0);  // too few points: skipped
  EXPECT_EQ(g.run(), 2);
  EXPECT_EQ(g.collapsed(spread(0.9, 500)), 3);  // the third collapsed frame resets
  EXPECT_EQ(g.run(), 0);
  EXPECT_EQ(g.collapsed(spread(0.95, 500)), 0);
  EXPECT_EQ(g.collapsed(spread(0.5, 500)), 0);  // a healthy frame breaks the run
  EXPECT_EQ(g.run(), 0);
  g.set_run(2);  // as a resumed run restores it
  EXPECT_EQ(g.collapsed(spread(1.0, 500)), 3);
  methods::CollapseGuard off(false, 0.9, 1, 0), no_frames(true, 0.9, 0, 0);
  EXPECT_EQ(off.collapsed(spread(1.0, 500)), 0);
  EXPECT_EQ(no_frames.collapsed(spread(1.0, 500)), 0);
}

// The spread of a prediction against a hand count: 3 of 4 points in class 1 of 4 classes.
TEST(CollapseGuard, ClassSpreadOfAPrediction) {
  methods::FrameResult fr;
  fr.prob3d = Tensor::zeros({4, 4});
  for (int64_t i = 0; i < 4; ++i) fr.prob3d[i * 4 + (i == 3 ? 2 : 1)] = 1.0f;
  const methods::ClassSpread s = methods::class_spread(fr);
  EXPECT_EQ(s.points, 4);
  EXPECT_DOUBLE_EQ(s.top, 0.75);
  EXPECT_NEAR(s.entropy, -(0.75 * std::log(0.75) + 0.25 * std::log(0.25)) / std::log(4.0), 1e-12);
  EXPECT_EQ(methods::class_spread(methods::FrameResult{}).points, 0);
}
