#include <gtest/gtest.h>

#include "comac/data/kitti/semantic_kitti.h"
#include "comac/methods/method.h"
#include "comac/methods/runner.h"
#include "tests/comac/method_fixtures.h"
#include "tests/support/test_support.h"

using namespace comac;

namespace {
// One small simulated sequence (night: hard for the source model) of n frames.
data::Stream tiny_stream(int64_t n) {
  data::StreamConfig cfg = data::parse_stream_config(
      "stream tiny\nclasses s2s\nimage 120x75\nsequence night seed=7 conditions=night lidar=synthia64 camera=wide "
      "frames=" + std::to_string(n) + "\n", "tiny stream");
  return data::Stream(cfg);
}
}  // namespace

// An adversarial stream: every point of every frame at one place, a black image. Whatever the
// model, every point gets the same class: a collapse. The guard must see it after
// collapse_frames frames, rebuild the method from the source model, say so, and do it again
// while the stream stays degenerate.
TEST(CollapseGuard, AdversarialStreamTriggersResetsToTheSourceModel) {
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
