// The asynchronous two-core mode. The triple buffer hands over only whole, newest values
// (two threads, a torn slot would show); the virtual-time schedule is checked against
// hand-computed timelines; every method's prediction_state() is all its predict() reads
// (a copy given it predicts the same bits); a threaded run that follows a schedule equals a
// serial emulation of that schedule bit for bit, every time; a wall-clock run's recorded
// schedule, replayed, gives the wall run's bits (no prediction saw half an update); and the
// errors.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "autograd/tape.h"
#include "comac/methods/runner.h"
#include "comac/methods/runner/async_engine.h"
#include "comac/methods/runner/async_schedule.h"
#include "comac/methods/runner/frame_parts.h"
#include "tensor/storage.h"
#include "comac/methods/common/adapt_setup.h"
#include "comac/util/triple_index.h"
#include "tests/comac/needs_simulator.h"
#include "tests/comac/method_fixtures.h"
#include "tests/support/error_text.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::methods;

TEST(TripleIndex, TheReaderTakesOnlyTheNewestPublishedSlot) {
  TripleIndex t;
  int slot[3] = {-1, -1, -1};
  EXPECT_FALSE(t.fresh());
  EXPECT_FALSE(t.take());
  slot[t.back()] = 1;
  t.publish();
  slot[t.back()] = 2;
  t.publish();  // replaces 1, which was never taken
  ASSERT_TRUE(t.take());
  EXPECT_EQ(slot[t.front()], 2);
  EXPECT_FALSE(t.take());  // nothing newer: front stays
  EXPECT_EQ(slot[t.front()], 2);
  slot[t.back()] = 3;  // the writer never gets the reader's slot
  EXPECT_NE(t.back(), t.front());
  t.publish();
  ASSERT_TRUE(t.take());
  EXPECT_EQ(slot[t.front()], 3);
}

TEST(TripleIndex, TwoThreadsNeverSeeATornOrOlderValue) {
  // Each slot holds 256 copies of a counter; the reader must see them all equal, and the
  // counter never going back.
  constexpr int kWords = 256, kValues = 20000;
  static std::atomic<int> sink{0};
  std::vector<int> slots[3];
  for (auto& s : slots) s.assign(kWords, -1);
  TripleIndex t;
  std::thread writer([&] {
    for (int v = 0; v < kValues; ++v) {
      std::vector<int>& s = slots[t.back()];
      for (int w = 0; w < kWords; ++w) s[w] = v;
      t.publish();
    }
  });
  int last = -1, torn = 0, backwards = 0, seen = 0;
  while (last < kValues - 1) {
    if (!t.take()) continue;
    const std::vector<int>& s = slots[t.front()];
    const int v = s[0];
    for (int w = 1; w < kWords; ++w) torn += s[w] != v;
    backwards += v < last;
    last = v;
    seen++;
  }
  writer.join();
  sink += seen;
  EXPECT_EQ(torn, 0);
  EXPECT_EQ(backwards, 0);
  EXPECT_GE(seen, 1);
}

TEST(AsyncSchedule, PlannedTimelinesByHand) {
  // 10 Hz, predictions 20 ms, steps 150 ms, one drive of 6 frames. Frames are handed over at
  // arrival (0, 100, ... 500). The adapting core: frame 0 at 0..150; at 150 the newest is 1
  // (150..300); at 300 frame 3 (arrived at 300: 300..450); at 450 frame 4 (450..600); at 600
  // frame 5 (600..750). A prediction at t uses the steps ended by t: frame 2 (200) 1 step,
  // frame 3 (300) 2, frame 4 (400) 2, frame 5 (500) 3.
  AsyncSchedule a = plan_async({6}, 10, {.predict_ms = 20, .step_ms = 150});
  EXPECT_EQ(a.step_frames, (std::vector<int64_t>{0, 1, 3, 4, 5}));
  EXPECT_EQ(a.weights, (std::vector<int64_t>{0, 0, 1, 2, 2, 3}));
  EXPECT_EQ(a.latency_ms, (std::vector<double>(6, 20.0)));
  a.check(6, "hand");

  // Predictions slower than the period (130 ms at 10 Hz) back up: frame i starts at 130 i,
  // latency 30 i + 130. Steps of 50 ms: 0 (0..50), then frame 1 handed at 130 (130..180), 2 at
  // 260, 3 at 390. A second drive of 2 frames starts afresh, with all 4 steps behind it.
  AsyncSchedule b = plan_async({4, 2}, 10, {.predict_ms = 130, .step_ms = 50});
  EXPECT_EQ(b.step_frames, (std::vector<int64_t>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(b.weights, (std::vector<int64_t>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(b.latency_ms, (std::vector<double>{130, 160, 190, 220, 130, 160}));
  b.check(6, "hand");
  const AsyncSchedule back = AsyncSchedule::from_json(b.to_json(), "round trip");
  EXPECT_EQ(back.step_frames, b.step_frames);
  EXPECT_EQ(back.weights, b.weights);
}

TEST(AsyncSchedule, ANonCausalScheduleIsAnErrorNamingTheFrame) {
  AsyncSchedule a;
  a.step_frames = {0, 2};
  a.weights = {0, 1, 2, 2};  // frame 2 predicted with the step on frame 2 itself
  EXPECT_NE(test::error_text([&] { a.check(4, "sched"); }).find("frame 2"), std::string::npos);
  a.weights = {0, 1, 1, 0};
  EXPECT_NE(test::error_text([&] { a.check(4, "sched"); }).find("fewer than frame 2"), std::string::npos);
  a.weights = {0, 1, 1};
  EXPECT_NE(test::error_text([&] { a.check(4, "sched"); }).find("3 frames"), std::string::npos);
  a.weights = {0, 1, 1, 2};
  a.step_frames = {2, 0};
  EXPECT_NE(test::error_text([&] { a.check(4, "sched"); }).find("not after"), std::string::npos);
}

namespace {
const models::SourceModel& source() {
  static const models::SourceModel src = test::tiny_source(41);
  return src;
}

// Every frame of a stream, kept (the serial emulation steps on earlier ones).
std::vector<data::Frame> frames_of(data::Stream s) {
  std::vector<data::Frame> out;
  data::Frame f;
  while (s.next(f)) {
    out.push_back(std::move(f));
    f = data::Frame();
  }
  return out;
}

// Bit-identical, or both absent.
bool same(const Tensor& a, const Tensor& b) {
  return a.defined() && b.defined() ? test::bitwise_equal(a, b) : a.defined() == b.defined();
}

struct Probs {
  std::vector<Tensor> p2, p3;
};

// The reference: one thread, no clock. Before frame i is predicted, the adapter has taken the
// schedule's first weights[i] steps and a predicting copy was given its models.
Probs serial_emulation(const std::string& method, const std::vector<data::Frame>& frames, const AsyncSchedule& a) {
  std::unique_ptr<Method> adapter = make_method(method, source(), json::Value(), 5);
  std::unique_ptr<Method> copy = make_method(method, source(), json::Value(), 5);
  const PredictionState from = adapter->prediction_state(), to = copy->prediction_state();
  Probs out;
  size_t done = 0;
  for (size_t i = 0; i < frames.size(); ++i) {
    if (done < static_cast<size_t>(a.weights[i])) {
      while (done < static_cast<size_t>(a.weights[i])) {
        adapter->step(frames[static_cast<size_t>(a.step_frames[done++])]);
        ag::tape().reset();
      }
      copy_prediction(from, to);
    }
    FrameResult r = copy->predict(frames[i]);
    ag::tape().reset();
    out.p2.push_back(r.prob2d.defined() ? r.prob2d.clone() : Tensor());
    out.p3.push_back(r.prob3d.clone());
  }
  return out;
}

RunOptions async_options(const std::string& method, Probs& probs) {
  RunOptions opt;
  opt.async = true;
  opt.realtime_hz = 10;
  opt.make_copy = [method] { return make_method(method, source(), json::Value(), 5); };
  opt.on_frame = [&probs](const data::Frame&, const FrameResult& r) {
    probs.p2.push_back(r.prob2d.defined() ? r.prob2d.clone() : Tensor());
    probs.p3.push_back(r.prob3d.clone());
  };
  return opt;
}

void expect_same_bits(const Probs& a, const Probs& b, const std::string& what) {
  ASSERT_EQ(a.p3.size(), b.p3.size()) << what;
  for (size_t i = 0; i < a.p3.size(); ++i) {
    EXPECT_TRUE(same(a.p2[i], b.p2[i])) << what << ": 2D, frame " << i;
    EXPECT_TRUE(same(a.p3[i], b.p3[i])) << what << ": 3D, frame " << i;
  }
}
}  // namespace

class EveryMethodAsync : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryMethodAsync, ACopyGivenThePredictionModelsPredictsTheSameBits) {
  const std::string name = GetParam();
  std::unique_ptr<Method> a = make_method(name, source(), json::Value(), 5);
  std::unique_ptr<Method> b = make_method(name, source(), json::Value(), 5);
  Rng rng(17);
  for (int i = 0; i < 3; ++i) {
    a->step(test::random_frame(rng));
    ag::tape().reset();
  }
  copy_prediction(a->prediction_state(), b->prediction_state());
  const data::Frame f = test::random_frame(rng);
  const FrameResult ra = a->predict(f), rb = b->predict(f);
  ag::tape().reset();
  EXPECT_TRUE(same(ra.prob2d, rb.prob2d)) << name;
  EXPECT_TRUE(same(ra.prob3d, rb.prob3d)) << name;
  // And the steps did change what a gradient method predicts (the copy was needed).
  if (name == "tent" || name == "comac") {
    std::unique_ptr<Method> fresh = make_method(name, source(), json::Value(), 5);
    const FrameResult rf = fresh->predict(f);
    ag::tape().reset();
    EXPECT_FALSE(same(ra.prob3d, rf.prob3d)) << name;
  }
}

// CoMAC scoring a fused label reads the queue centroids too: a copy given the teacher alone
// predicts otherwise once the queues have moved; given the whole state, the same bits. Every
// reading of comac.predict, so that the student's is copied when it is the one scored.
TEST(ComacAsync, EveryScoredReadingIsCopiedWithWhatItReads) {
  for (const char* reading : {"teacher", "student", "impa", "xmpf"}) {
    const json::Value settings = json::parse(std::string(R"({"tau_cf": 0.0, "predict": ")") + reading + "\"}");
    std::unique_ptr<Method> a = make_method("comac", source(), settings, 5);
    std::unique_ptr<Method> b = make_method("comac", source(), settings, 5);
    std::unique_ptr<Method> c = make_method("comac", source(), settings, 5);
    Rng rng(23);
    // Smaller configuration under emulation: one step before the copy instead of three.
    const int steps = test::under_emulation() ? 1 : 3;
    for (int i = 0; i < steps; ++i) {
      a->step(test::random_frame(rng));
      ag::tape().reset();
    }
    const PredictionState from = a->prediction_state();
    copy_prediction(from, b->prediction_state());
    const PredictionState models_only{from.models, {}};
    copy_prediction(models_only, {c->prediction_state().models, {}});
    const data::Frame f = test::random_frame(rng);
    const FrameResult ra = a->predict(f), rb = b->predict(f), rc = c->predict(f);
    ag::tape().reset();
    EXPECT_TRUE(same(ra.prob2d, rb.prob2d)) << reading;
    EXPECT_TRUE(same(ra.prob3d, rb.prob3d)) << reading;
    const bool reads_centroids = std::string(reading) == "impa" || std::string(reading) == "xmpf";
    EXPECT_EQ(from.tensors.size(), reads_centroids ? 2u : 0u) << reading;
    EXPECT_EQ(same(ra.prob3d, rc.prob3d), !reads_centroids) << reading;
  }
}

INSTANTIATE_TEST_SUITE_P(Registry, EveryMethodAsync, ::testing::ValuesIn(method_names()),
                         [](const auto& info) { return info.param; });

TEST(AsyncRun, FollowingAScheduleEqualsTheSerialEmulationEveryTime) {
  COMAC_SKIP_WITHOUT_SIMULATOR();
  for (const std::string method : {"tent", "comac"}) {
    const std::vector<data::Frame> frames = frames_of(test::tiny_stream(8));
    const AsyncSchedule plan = plan_async({8}, 10, {.predict_ms = 20, .step_ms = 150});
    ASSERT_EQ(plan.step_frames, (std::vector<int64_t>{0, 1, 3, 4, 6, 7}));  // the timeline above, two frames on
    const Probs ref = serial_emulation(method, frames, plan);
    for (int run = 0; run < 2; ++run) {
      Probs got;
      RunOptions opt = async_options(method, got);
      opt.use_schedule = true;
      opt.schedule = plan;
      std::unique_ptr<Method> m = make_method(method, source(), json::Value(), 5);
      data::Stream stream = test::tiny_stream(8);
      RunResult r = run_method(m, stream, opt);
      expect_same_bits(ref, got, method + " run " + std::to_string(run));
      EXPECT_EQ(r.realtime.at("adapted_frames").as_int(), 6);
      const AsyncSchedule taken = AsyncSchedule::from_json(r.realtime.at("schedule"), "taken");
      EXPECT_EQ(taken.step_frames, plan.step_frames);
      EXPECT_EQ(taken.weights, plan.weights);
    }
  }
}

TEST(AsyncRun, AWallClockRunReplayedFromItsScheduleGivesItsBits) {
  COMAC_SKIP_WITHOUT_SIMULATOR();
  // 50 Hz: the tiny model's steps take about a period, so the schedule is whatever the
  // machine makes of it; replaying it must give the same predictions.
  Probs wall;
  RunOptions opt = async_options("tent", wall);
  opt.realtime_hz = 50;
  std::unique_ptr<Method> m = make_method("tent", source(), json::Value(), 5);
  data::Stream stream = test::tiny_stream(12);
  RunResult r = run_method(m, stream, opt);
  EXPECT_EQ(r.frames, 12);
  EXPECT_EQ(r.realtime.at("clock").as_string(), "wall");
  const AsyncSchedule taken = AsyncSchedule::from_json(r.realtime.at("schedule"), "wall run");
  taken.check(12, "wall run");
  ASSERT_GE(taken.step_frames.size(), 1u);
  const Probs ref = serial_emulation("tent", frames_of(test::tiny_stream(12)), taken);
  expect_same_bits(ref, wall, "wall run against its serial emulation");
  Probs replay;
  RunOptions again = async_options("tent", replay);
  again.realtime_hz = 50;
  again.use_schedule = true;
  again.schedule = taken;
  std::unique_ptr<Method> m2 = make_method("tent", source(), json::Value(), 5);
  data::Stream s2 = test::tiny_stream(12);
  run_method(m2, s2, again);
  expect_same_bits(wall, replay, "replay");
}

TEST(AsyncRun, ThePredictingPathAllocatesNothingOnceWarm) {
  COMAC_SKIP_WITHOUT_SIMULATOR();
  // The predicting thread's whole frame (weights, hand-over, prediction in its pool bracket)
  // after four warm frames: no operator new on that thread, no new block from the system.
  for (const std::string method : {"tent", "comac"}) {
    std::unique_ptr<Method> adapter = make_method(method, source(), json::Value(), 5);
    const std::vector<data::Frame> frames = frames_of(test::tiny_stream(10));
    AsyncEngine engine(*adapter, [&] { return make_method(method, source(), json::Value(), 5); });
    uint64_t news = 0, blocks = 0;
    for (size_t g = 0; g < frames.size(); ++g) {
      const uint64_t n0 = test::thread_operator_new_calls(), b0 = StoragePool::current().stats().os_allocations;
      Method& p = engine.predictor(static_cast<int64_t>(g));
      engine.hand_over(frames[g], static_cast<int64_t>(g));
      FrameResult fr;
      timed_frame(p, frames[g], fr, false);
      fr = FrameResult();
      if (g >= 4) {
        news += test::thread_operator_new_calls() - n0;
        blocks += StoragePool::current().stats().os_allocations - b0;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));  // let the adapting thread publish now and then
    }
    engine.drain();
    EXPECT_GE(engine.step_frames().size(), 1u) << method;
    EXPECT_EQ(news, 0u) << method;
    EXPECT_EQ(blocks, 0u) << method;
  }
}

namespace {
class FailingMethod : public test::UniformMethod {
 public:
  FrameResult step(const data::Frame& f) override {
    if (++steps_ == 2) throw Error("the second step fails");
    return predict(f);
  }

 private:
  int steps_ = 0;
};
}  // namespace

TEST(AsyncRun, AnErrorOnTheAdaptingThreadEndsTheRunWithIt) {
  COMAC_SKIP_WITHOUT_SIMULATOR();
  FailingMethod m;
  RunOptions opt;
  opt.async = true;
  opt.realtime_hz = 10;
  opt.make_copy = [] { return std::make_unique<FailingMethod>(); };
  // Following a schedule (steps on frames 0, 1, 2): the second step is certain to run.
  opt.use_schedule = true;
  opt.schedule.step_frames = {0, 1, 2};
  opt.schedule.weights = {0, 0, 0, 0, 0, 0};
  data::Stream stream = test::tiny_stream(6);
  EXPECT_NE(test::error_text([&] { run_method(m, stream, opt); }).find("the second step fails"), std::string::npos);
}

TEST(AsyncRun, OptionsItCannotHonourAreErrors) {
  test::UniformMethod m;
  data::Stream stream = test::tiny_stream(2);
  RunOptions opt;
  opt.async = true;
  EXPECT_NE(test::error_text([&] { run_method(m, stream, opt); }).find("--realtime"), std::string::npos);
  opt.realtime_hz = 10;
  EXPECT_NE(test::error_text([&] { run_method(m, stream, opt); }).find("copies"), std::string::npos);
  opt.make_copy = [] { return std::make_unique<test::UniformMethod>(); };
  opt.state_dir = "/tmp/never";
  EXPECT_NE(test::error_text([&] { run_method(m, stream, opt); }).find("resumable"), std::string::npos);
  opt.state_dir.clear();
  opt.use_schedule = true;
  opt.schedule.weights = {0};  // the stream has 2 frames
  EXPECT_NE(test::error_text([&] { run_method(m, stream, opt); }).find("weights for 1 frames; the stream has 2"),
            std::string::npos);
}
