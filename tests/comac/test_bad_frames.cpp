#include <gtest/gtest.h>

#include "autograd/tape.h"
#include "comac/methods/method.h"
#include "kernels/elementwise.h"
#include "tests/comac/method_fixtures.h"

using namespace comac;

namespace {
bool finite(const Tensor& t) { return !t.defined() || kernels::count_nonfinite(t.data(), t.numel()) == 0; }

std::vector<std::pair<std::string, data::Frame>> bad_frames() {
  Rng rng(31);
  std::vector<std::pair<std::string, data::Frame>> v;
  v.push_back({"no points", test::random_frame(rng, 0)});
  v.push_back({"one point", test::random_frame(rng, 1)});
  data::Frame same = test::random_frame(rng, 150);
  for (int64_t i = 0; i < 150; ++i)
    for (int j = 0; j < 4; ++j) same.points[i * 4 + j] = same.points[j];  // all in one voxel
  v.push_back({"all points in one voxel", same});
  data::Frame black = test::random_frame(rng, 150);
  black.image.zero();
  v.push_back({"black image", black});
  data::Frame white = test::random_frame(rng, 150);
  white.image.fill(1.0f);
  v.push_back({"saturated image", white});
  v.push_back({"no camera", test::random_frame(rng, 150, 24, 40, false)});
  return v;
}
}  // namespace

// Every method on every degenerate frame: a prediction of the right shape, no NaN anywhere,
// and the frames after still work.
TEST(BadFrames, EveryMethodPredictsAndStaysFinite) {
  models::SourceModel src = test::tiny_source(41);
  const json::Value settings = json::parse(R"({"comac": {"n_q": 32, "n_enq": 8, "tau_cf": 0.0, "resize": [0.5],
                                              "rotate": [180]}, "cotta": {"resize": [0.5], "rotate": [180]}})");
  for (const std::string& name : methods::method_names()) {
    std::unique_ptr<methods::Method> m =
        methods::make_method(name, src, settings.has(name) ? settings.at(name) : json::Value(), 1);
    Rng rng(5);
    for (auto& [what, f] : bad_frames()) {
      methods::FrameResult r;
      ASSERT_NO_THROW(r = m->step(f)) << name << " on " << what;
      ag::tape().reset();
      const int64_t n = f.num_points();
      ASSERT_TRUE(r.prob3d.defined()) << name << " on " << what;
      EXPECT_EQ(r.prob3d.size(0), n) << name << " on " << what;
      if (f.image.defined() && n > 0) {
        EXPECT_TRUE(r.prob2d.defined()) << name << " on " << what;
      }
      if (!f.image.defined()) {
        EXPECT_FALSE(r.prob2d.defined() && r.prob2d.size(0) > 0) << name << " on " << what;
      }
      EXPECT_TRUE(finite(r.prob2d) && finite(r.prob3d)) << name << " on " << what;
      EXPECT_TRUE(std::isfinite(r.loss)) << name << " on " << what;
      // A normal frame after the bad one still gives finite output.
      methods::FrameResult after = m->step(test::random_frame(rng, 120));
      ag::tape().reset();
      EXPECT_TRUE(finite(after.prob2d) && finite(after.prob3d)) << name << " after " << what;
    }
  }
}
