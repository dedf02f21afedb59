// The guards beyond the paper: the drift guard's arithmetic on hand-made agreement sequences,
// the fixed-period reset's schedule, the signals on hand-made predictions, and in a run: a
// reset gives back the source model exactly, and a killed and resumed guarded run gives the
// bits of an uninterrupted one.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <stdexcept>

#include "comac/methods/method.h"
#include "comac/methods/runner.h"
#include "comac/methods/runner/drift_guard.h"
#include "comac/methods/runner/periodic_reset.h"
#include "tests/comac/needs_simulator.h"
#include "tests/comac/method_fixtures.h"
#include "tests/support/test_support.h"

using namespace comac;

namespace {
methods::DriftGuardOptions hand_options() {
  methods::DriftGuardOptions o;
  o.check_every = 1;
  o.baseline_checks = 3;
  o.ema_weight = 0.5;
  o.drop = 0.1;
  o.min_checks = 2;
  return o;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), 8 * a.size()) == 0);
}
}  // namespace

// Level 0.9 from three checks; EMA (weight 0.5) 0.875 after 0.85 (no reset: above 0.8), then
// 0.7875 after 0.7 (below 0.8: reset). After the restart the EMA starts from the next check,
// and no reset comes before min_checks (2) checks: 0.5 alone does not, 0.9 then (EMA 0.7) does.
TEST(DriftGuard, HandSequenceTriggersWhereTheArithmeticSays) {
  methods::DriftGuard g(hand_options());
  EXPECT_TRUE(std::isnan(g.level()));
  EXPECT_FALSE(g.observe(0.9));
  EXPECT_FALSE(g.observe(0.2));  // a baseline check never resets, however low
  EXPECT_FALSE(g.observe(0.7));  // level (0.9 + 0.2 + 0.7) / 3 = 0.6
  EXPECT_NEAR(g.level(), 0.6, 1e-12);
  methods::DriftGuard h(hand_options());
  for (int i = 0; i < 3; ++i) EXPECT_FALSE(h.observe(0.9));
  EXPECT_NEAR(h.level(), 0.9, 1e-12);
  EXPECT_FALSE(h.observe(0.85));
  EXPECT_NEAR(h.ema(), 0.875, 1e-12);
  EXPECT_FALSE(h.observe(NAN));  // an unchecked frame changes nothing
  EXPECT_TRUE(h.observe(0.7));
  EXPECT_NEAR(h.ema(), 0.5 * 0.875 + 0.5 * 0.7, 1e-12);
  h.restart();
  EXPECT_TRUE(std::isnan(h.ema()));
  EXPECT_FALSE(h.observe(0.5));  // one check since the restart: held
  EXPECT_NEAR(h.ema(), 0.5, 1e-12);
  EXPECT_TRUE(h.observe(0.9));  // EMA 0.7 < 0.8
  EXPECT_NEAR(h.level(), 0.9, 1e-12);  // the level stays the early run's
}

// A noisy but level sequence (0.9 +- 0.05) never resets; a slow fall by 0.002 a check does,
// once the EMA is 0.1 below the level, not before.
TEST(DriftGuard, NoisyLevelSequenceNeverTriggersASlowFallDoes) {
  methods::DriftGuardOptions o = hand_options();
  o.ema_weight = 0.2;
  methods::DriftGuard quiet(o);
  for (int i = 0; i < 1000; ++i) EXPECT_FALSE(quiet.observe(0.9 + (i % 2 ? 0.05 : -0.05))) << i;
  methods::DriftGuard falling(o);
  int fired = -1;
  double ema_then = 0;
  for (int i = 0; i < 200 && fired < 0; ++i)
    if (falling.observe(0.9 - 0.002 * i)) fired = i, ema_then = falling.ema();
  ASSERT_GT(fired, 3);
  EXPECT_LT(ema_then, falling.level() - 0.1);
  // The EMA of a line falling by s a check lags it by s (1 - w) / w: 0.008 here, so the
  // agreement itself is near 0.9 - 0.1 - 0.008 when it fires (a check of slack either way).
  EXPECT_NEAR(0.9 - 0.002 * fired, falling.level() - 0.1 - 0.008, 0.0025);
}

TEST(DriftGuard, ChecksEveryKthFrameAndStateRoundTrips) {
  methods::DriftGuardOptions o = hand_options();
  o.check_every = 3;
  methods::DriftGuard g(o);
  std::vector<int> due;
  for (int i = 0; i < 10; ++i)
    if (g.check_due()) due.push_back(i);
  EXPECT_EQ(due, (std::vector<int>{0, 3, 6, 9}));
  methods::DriftGuard off(methods::DriftGuardOptions{});
  EXPECT_FALSE(off.on());
  EXPECT_FALSE(off.check_due());
  EXPECT_FALSE(off.observe(0.0));
  // A guard restored from another's state continues exactly as the other does.
  methods::DriftGuard a(hand_options()), b(hand_options());
  const double xs[] = {0.9, 0.91, 0.89, 0.86, 0.8, 0.75, 0.7, 0.6};
  for (int i = 0; i < 4; ++i) a.observe(xs[i]);
  b.set_state(a.state());
  for (int i = 4; i < 8; ++i) {
    EXPECT_EQ(a.observe(xs[i]), b.observe(xs[i])) << i;
    EXPECT_EQ(a.ema(), b.ema());
  }
  EXPECT_THROW(b.set_state({1.0, 2.0}), Error);
  methods::DriftGuardOptions bad = hand_options();
  bad.drop = 0;
  EXPECT_THROW(methods::DriftGuard{bad}, Error);
}

TEST(PeriodicReset, DueEveryNFramesSinceTheLastReset) {
  EXPECT_FALSE(methods::periodic_reset_due(0, 100, {}));
  EXPECT_FALSE(methods::periodic_reset_due(4, 3, {}));
  EXPECT_TRUE(methods::periodic_reset_due(4, 4, {}));
  EXPECT_FALSE(methods::periodic_reset_due(4, 6, {4}));
  EXPECT_TRUE(methods::periodic_reset_due(4, 8, {4}));
  EXPECT_FALSE(methods::periodic_reset_due(4, 8, {4, 6}));  // another guard reset at 6
  EXPECT_TRUE(methods::periodic_reset_due(4, 10, {4, 6}));
}

// Hand predictions: 4 points of 3 classes, the xM class is the argmax of the modalities' mean.
TEST(DriftGuard, AgreementAndConfidenceOfHandPredictions) {
  auto probs = [](std::vector<float> v) {
    Tensor t = Tensor::empty({4, 3});
    for (int64_t i = 0; i < 12; ++i) t[i] = v[static_cast<size_t>(i)];
    return t;
  };
  methods::FrameResult a, b;
  a.prob3d = probs({0.6f, 0.3f, 0.1f, 0.2f, 0.7f, 0.1f, 0.1f, 0.1f, 0.8f, 0.5f, 0.4f, 0.1f});  // 0 1 2 0
  b.prob2d = probs({0.1f, 0.8f, 0.1f, 0.1f, 0.8f, 0.1f, 0.1f, 0.1f, 0.8f, 0.1f, 0.1f, 0.8f});
  b.prob3d = probs({0.9f, 0.05f, 0.05f, 0.2f, 0.7f, 0.1f, 0.1f, 0.1f, 0.8f, 0.5f, 0.4f, 0.1f});
  // b's means: (0.5 0.425 0.075) (0.15 0.75 0.1) (0.1 0.1 0.8) (0.3 0.25 0.45): classes 0 1 2 2
  EXPECT_DOUBLE_EQ(methods::xm_agreement(a, b), 0.75);
  EXPECT_DOUBLE_EQ(methods::xm_agreement(a, a), 1.0);
  EXPECT_NEAR(methods::xm_confidence(a), (0.6 + 0.7 + 0.8 + 0.5) / 4, 1e-6);
  EXPECT_NEAR(methods::xm_confidence(b), (0.5 + 0.75 + 0.8 + 0.45) / 4, 1e-6);
  EXPECT_TRUE(std::isnan(methods::xm_agreement(methods::FrameResult{}, a)));
  methods::FrameResult c;
  c.prob3d = Tensor::full({5, 3}, 1.0f / 3);
  EXPECT_THROW(methods::xm_agreement(a, c), Error);
}

namespace {
const json::Value& tent_settings() {
  static const json::Value s = json::parse(R"({"lr": 0.01})");
  return s;
}
// The 3D probabilities a method predicts on a frame.
Tensor predicted(methods::Method& m, const data::Frame& f) { return m.predict(f).prob3d; }
}  // namespace

// A fixed-period reset after the stream's last frame leaves the method as the source model
// built afresh: its prediction equals a new method's bit for bit, and differs from the
// prediction of the same run without the reset (the learning did change the weights).
TEST(PeriodicReset, ResetRestoresTheSourceModelExactly) {
  COMAC_SKIP_WITHOUT_SIMULATOR();
  models::SourceModel src = test::tiny_source(31);
  data::Stream stream = test::tiny_stream(8, "night", 7);
  data::Frame probe;
  ASSERT_TRUE(stream.next(probe));
  auto make = [&] { return methods::make_method("tent", src, tent_settings(), 1); };
  methods::RunOptions opt;
  opt.rebuild = make;
  opt.collapse_frames = 0;
  opt.reset_every = 4;
  std::unique_ptr<methods::Method> m = make();
  stream.rewind();
  const methods::RunResult r = methods::run_method(m, stream, opt);
  EXPECT_EQ(r.resets, (std::vector<int64_t>{4, 8}));
  std::unique_ptr<methods::Method> fresh = make(), unreset = make();
  methods::RunOptions plain;
  stream.rewind();
  methods::run_method(unreset, stream, plain);
  const Tensor pr = predicted(*m, probe), pf = predicted(*fresh, probe), pu = predicted(*unreset, probe);
  ASSERT_EQ(pr.numel(), pf.numel());
  EXPECT_EQ(std::memcmp(pr.data(), pf.data(), 4 * pr.numel()), 0);
  EXPECT_NE(std::memcmp(pu.data(), pf.data(), 4 * pu.numel()), 0);
  // Without an owner to rebuild, the reset is refused, not skipped.
  std::unique_ptr<methods::Method> n = make();
  stream.rewind();
  EXPECT_THROW(methods::run_method(*n, stream, opt), Error);
}

// A guarded run (tent at a high rate, a check on every frame, a tight drop so that it resets)
// killed after 7 frames and resumed from its state gives the uninterrupted run's bits: curve,
// resets and every signal of the guard.
TEST(DriftGuard, KilledAndResumedRunGivesTheSameBits) {
  COMAC_SKIP_WITHOUT_SIMULATOR();
  models::SourceModel src = test::tiny_source(32);
  auto make = [&] { return methods::make_method("tent", src, tent_settings(), 1); };
  methods::RunOptions opt;
  opt.rebuild = make;
  opt.make_reference = make;
  opt.collapse_frames = 0;
  opt.drift.check_every = 1;
  opt.drift.baseline_checks = 2;
  opt.drift.min_checks = 1;
  opt.drift.drop = 0.01;
  opt.drift.ema_weight = 0.5;
  data::Stream stream = test::tiny_stream(12, "night", 7);
  std::unique_ptr<methods::Method> m = make();
  const methods::RunResult whole = methods::run_method(m, stream, opt);
  ASSERT_EQ(whole.drift_agreement.size(), 12u);
  ASSERT_FALSE(whole.resets.empty()) << "the test's drop should make the guard reset";
  EXPECT_EQ(whole.drift_agreement[0], 1.0);  // the first frame: nothing adapted yet

  methods::RunOptions killed = opt;
  killed.state_dir = test::temp_dir("drift-resume");
  killed.state_every = 3;
  killed.identity.method = "drift-resume";
  killed.identity.adapt = json::Value::object();
  killed.progress = [](const methods::RunProgress& p) {
    if (p.frames_done == 7) throw std::runtime_error("killed");
  };
  stream.rewind();
  std::unique_ptr<methods::Method> k = make();
  EXPECT_THROW(methods::run_method(k, stream, killed), std::runtime_error);
  killed.progress = nullptr;
  stream.rewind();
  std::unique_ptr<methods::Method> resumed_method = make();
  const methods::RunResult resumed = methods::run_method(resumed_method, stream, killed);
  EXPECT_EQ(resumed.resumed_at, 6);
  EXPECT_EQ(resumed.resets, whole.resets);
  EXPECT_TRUE(same_bits(resumed.frame_miou, whole.frame_miou));
  EXPECT_TRUE(same_bits(resumed.drift_agreement, whole.drift_agreement));
  EXPECT_TRUE(same_bits(resumed.drift_ema, whole.drift_ema));
  EXPECT_TRUE(same_bits(resumed.frame_confidence, whole.frame_confidence));
}
