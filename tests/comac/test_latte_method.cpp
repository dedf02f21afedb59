// Latte in the harness: its defaults; ST voxels that match a past frame's point to the
// current one through the ego poses (worked by hand); its window carried through --state
// bit for bit; only the norm layers adapt; missing poses and non-finite teachers are errors.
#include <gtest/gtest.h>

#include <cmath>

#include "autograd/tape.h"
#include "comac/methods/latte/latte_method.h"
#include "tests/comac/method_fixtures.h"
#include "tests/support/error_text.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::methods;

namespace {
const models::SourceModel& shared_source() {
  static const models::SourceModel src = test::tiny_source(31);
  return src;
}
// The ego drives `dx` metres along x per frame: frame i's pose.
data::Frame driven_frame(Rng& rng, int64_t i, double dx) {
  data::Frame f = test::random_frame(rng, 180);
  f.index = i;
  f.pose[3] = dx * static_cast<double>(i);
  return f;
}
}  // namespace

TEST(Latte, DefaultsAreLattesSyntheticToKittiConfig) {
  const LatteSettings s = LatteSettings::from_json(json::Value(), "adapt.latte");
  EXPECT_EQ(s.window, 3);
  EXPECT_EQ(s.voxel, 0.2);
  EXPECT_EQ(s.range, 40.0);
  EXPECT_EQ(s.percentile, 0.9);
  EXPECT_EQ(s.ema, 0.99);
  EXPECT_EQ(s.lr, 1e-4);
  EXPECT_EQ(s.consistency, 0.3);
  EXPECT_THROW(LatteSettings::from_json(json::parse(R"({"window": 0})"), "adapt.latte"), Error);
  EXPECT_THROW(LatteSettings::from_json(json::parse(R"({"percentile": 1.5})"), "adapt.latte"), Error);
  EXPECT_THROW(LatteSettings::from_json(json::parse(R"({"params": "all"})"), "adapt.latte"), Error);
}

// Current frame at x = 5 m, the past frame 1 m behind. Point A is at (10.05, 0.05, 0.05)
// now; the past frame saw the same spot at (11.05, 0.05, 0.05) in its own coordinates. Both
// land in one 0.2 m voxel, whose mean softmax is the mean of the two one-hot rows and whose
// ST entropy is the mean of their entropies (0), not the entropy of the mean. Point B, 50 m
// out, is beyond the 40 m range. A past point left where it was (no pose) would be a voxel of
// its own: the matching is the poses' doing.
TEST(Latte, StVoxelsMatchAPastPointThroughThePoses) {
  data::Frame f;
  f.sequence = "s";
  f.has_pose = true;
  f.pose[3] = 5.0;
  f.points = Tensor::empty({2, 4});
  const float cur[8] = {10.05f, 0.05f, 0.05f, 0, 50, 0, 0, 0};
  for (int i = 0; i < 8; ++i) f.points[i] = cur[i];
  Tensor now = Tensor::empty({2, 2});
  const float p_now[4] = {1, 0, 1, 0};
  for (int i = 0; i < 4; ++i) now[i] = p_now[i];
  LatteWindow window(3);
  data::Frame past = f;
  past.pose[3] = 4.0;
  past.points = Tensor::empty({1, 4});
  const float pp[4] = {11.05f, 0.05f, 0.05f, 0};
  for (int i = 0; i < 4; ++i) past.points[i] = pp[i];
  Tensor before = Tensor::empty({1, 2});
  before[0] = 0, before[1] = 1;
  window.begin(past);
  window.push(past, before, before);
  window.begin(f);
  ASSERT_EQ(window.past().size(), 1u);
  StVoxels st;
  sparse::CoordHashTable table;
  StageTimer timer;
  const Tensor prob[2] = {now, now};
  build_st_voxels(st, table, f, prob, window, {}, timer);
  EXPECT_EQ(st.voxels, 1);
  EXPECT_EQ(st.current_voxel[0], 0);
  EXPECT_EQ(st.current_voxel[1], -1);
  for (int m = 0; m < 2; ++m) {
    EXPECT_FLOAT_EQ(st.prob[m][0], 0.5f);
    EXPECT_FLOAT_EQ(st.prob[m][1], 0.5f);
    EXPECT_NEAR(st.entropy[m][0], 0.0, 1e-6);
    EXPECT_EQ(st.reliable[m][0], 1);
  }
  bool named[3] = {false, false, false};
  for (int i = 0; i < timer.size(); ++i) {
    const std::string s = timer.stage(i).name;
    named[0] |= s == "window re-projection", named[1] |= s == "ST voxels", named[2] |= s == "entropy filter";
  }
  EXPECT_TRUE(named[0] && named[1] && named[2]);
  // Without the pose the past point stays 1 m off: two voxels.
  data::Frame still = past;
  still.pose = f.pose;
  LatteWindow unmoved(3);
  unmoved.begin(still);
  unmoved.push(still, before, before);
  unmoved.begin(f);
  build_st_voxels(st, table, f, prob, unmoved, {}, timer);
  EXPECT_EQ(st.voxels, 2);
}

TEST(Latte, WindowResumesBitIdenticallyAndIsInTheState) {
  Rng rng(7);
  std::vector<data::Frame> frames;
  for (int i = 0; i < 6; ++i) frames.push_back(driven_frame(rng, i, 0.8));
  LatteMethod a(shared_source(), LatteSettings{});
  for (int i = 0; i < 3; ++i) test::step_once(a, frames[i]);
  ASSERT_EQ(a.window().past().size(), 2u);
  ag::Checkpoint ck;
  a.save_state(ck);
  const std::string dir = test::temp_dir("latte-state");
  ck.save(dir + "/state.ckpt");
  LatteMethod b(shared_source(), LatteSettings{});
  b.load_state(ag::Checkpoint::load(dir + "/state.ckpt"));
  ASSERT_EQ(b.window().past().size(), 2u);
  for (size_t j = 0; j < 2; ++j) {
    EXPECT_TRUE(test::bitwise_equal(a.window().past()[j].points, b.window().past()[j].points));
    EXPECT_TRUE(test::bitwise_equal(a.window().past()[j].prob2d, b.window().past()[j].prob2d));
    EXPECT_EQ(a.window().past()[j].pose, b.window().past()[j].pose);
  }
  // The same weights without the window: the pseudo-labels part, so the window matters.
  LatteMethod c(shared_source(), LatteSettings{});
  c.load_state(ag::Checkpoint::load(dir + "/state.ckpt"));
  data::Frame other = frames[3];
  other.sequence = "elsewhere";  // a new sequence empties c's window
  bool differs = false;
  for (int i = 3; i < 6; ++i) {
    FrameResult ra = test::step_once(a, frames[i]), rb = test::step_once(b, frames[i]);
    EXPECT_TRUE(test::bitwise_equal(ra.prob2d, rb.prob2d)) << i;
    EXPECT_TRUE(test::bitwise_equal(ra.prob3d, rb.prob3d)) << i;
    EXPECT_EQ(ra.loss, rb.loss) << i;
    if (i == 3) {
      FrameResult rc = test::step_once(c, other);
      differs = rc.loss != ra.loss;
    }
  }
  EXPECT_TRUE(differs);
}

TEST(Latte, OnlyTheNormLayersAdapt) {
  LatteSettings fast;
  fast.lr = 1e-2;
  LatteMethod m(shared_source(), fast);
  Rng rng(8);
  for (int i = 0; i < 2; ++i) test::step_once(m, driven_frame(rng, i, 0.5));
  ag::Checkpoint ck;
  m.save_state(ck);
  int changed_norm = 0, changed_other = 0;
  // The teacher's parameters against the source's: the EMA moves only what the student adapts.
  const models::SourceModel& src = shared_source();
  for (auto [a, b] : {std::pair<const ag::Module*, std::string>{src.net2d.get(), "net2d"},
                      std::pair<const ag::Module*, std::string>{src.net3d.get(), "net3d"}}) {
    for (auto& np : a->named_parameters()) {
      const std::string name = "teacher." + b + "." + np.name;
      if (!ck.has(name)) continue;
      const bool diff = !test::bitwise_equal(ck.get(name), np.param->value());
      (np.param->kind() == ag::ParamKind::NormAffine ? changed_norm : changed_other) += diff;
    }
  }
  EXPECT_GT(changed_norm, 0);
  EXPECT_EQ(changed_other, 0);
}

TEST(Latte, NoPoseOrANonFiniteTeacherIsAnErrorNamingTheFrame) {
  LatteMethod m(shared_source(), LatteSettings{});
  Rng rng(9);
  data::Frame f = test::random_frame(rng, 100);
  f.has_pose = false;
  f.sequence = "08";
  f.index = 4;
  const std::string e = test::error_text([&] { test::step_once(m, f); });
  EXPECT_NE(e.find("latte: frame 4 of sequence '08' has no ego pose"), std::string::npos) << e;
  data::Frame bad = test::random_frame(rng, 100);
  bad.image[5] = NAN;
  bad.index = 17;
  const std::string n = test::error_text([&] { test::step_once(m, bad); });
  EXPECT_NE(n.find("latte teacher 2D prediction is not finite at frame 17"), std::string::npos) << n;
  EXPECT_TRUE(test::step_once(m, test::random_frame(rng, 100)).updated);
}
