// The run's diagnostics (analysis only): each label set is scored against the ground truth over
// the points it labels, values are recorded per frame with NaN for frames that did not report
// them; CoMAC's teacher labels are its scored prediction, and its queue provenance adds up to
// the confident points it enqueued.
#include <gtest/gtest.h>

#include <cmath>

#include "autograd/tape.h"
#include "comac/eval/segment_eval.h"
#include "comac/methods/comac/comac_method.h"
#include "comac/methods/runner.h"
#include "tests/comac/needs_simulator.h"
#include "tests/comac/method_fixtures.h"
#include "tests/support/error_text.h"

using namespace comac;
using namespace comac::methods;

namespace {

// Labels every point with the truth, every other point with the truth shifted by one, nothing
// (-100), and a value: the frame's number; a "late" set only from the second frame on.
class LabellingMethod : public test::UniformMethod {
 public:
  FrameResult step(const data::Frame& f) override {
    FrameResult r = predict(f);
    frames_++;
    if (!diagnostics_) return r;
    const int64_t n = f.num_points();
    IntTensor truth = f.labels.clone(), half = f.labels.clone(), none = IntTensor::full({n}, data::kIgnore);
    for (int64_t i = 1; i < n; i += 2)
      if (half[i] != data::kIgnore) half[i] = (half[i] + 1) % 11;
    r.analysis_labels = {{"truth", truth}, {"half", half}, {"none", none}};
    if (frames_ >= 2) r.analysis_labels.emplace_back("late", truth);
    r.analysis_values = {{"frame", static_cast<double>(frames_)}};
    return r;
  }

 private:
  int64_t frames_ = 0;
};

const std::vector<double>& series(const RunResult& r, const std::string& name) {
  for (const auto& s : r.diagnostics)
    if (s.first == name) return s.second;
  throw Error("no series " + name);
}
}  // namespace

TEST(RunDiagnostics, AccuracyOfEachLabelSetAgainstTheGroundTruth) {
  COMAC_SKIP_WITHOUT_SIMULATOR();
  data::Stream stream = test::tiny_stream(3);
  // The expected accuracy of "half", counted here frame by frame.
  std::vector<double> want_half;
  {
    data::Stream s2 = test::tiny_stream(3);
    data::Frame f;
    while (s2.next(f)) {
      int64_t n = 0, right = 0;
      for (int64_t i = 0; i < f.num_points(); ++i) {
        if (f.labels[i] == data::kIgnore) continue;
        n++;
        right += i % 2 == 0;
      }
      want_half.push_back(static_cast<double>(right) / n);
    }
  }
  LabellingMethod m;
  RunOptions opt;
  opt.diagnostics = true;
  RunResult r = run_method(m, stream, opt);
  ASSERT_EQ(r.frames, 3);
  for (const auto& s : r.diagnostics) EXPECT_EQ(s.second.size(), 3u) << s.first;
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(series(r, "truth")[i], 1.0);
    EXPECT_DOUBLE_EQ(series(r, "half")[i], want_half[i]);
    EXPECT_TRUE(std::isnan(series(r, "none")[i]));
    EXPECT_EQ(series(r, "frame")[i], i + 1.0);
  }
  EXPECT_TRUE(std::isnan(series(r, "late")[0]));
  EXPECT_EQ(series(r, "late")[2], 1.0);
  // Off: nothing recorded, and the method is not asked.
  data::Stream again = test::tiny_stream(2);
  LabellingMethod quiet;
  EXPECT_TRUE(run_method(quiet, again).diagnostics.empty());
  // Not with a resumable state.
  RunOptions bad = opt;
  bad.state_dir = "/tmp/comac-diagnostics-state";
  data::Stream third = test::tiny_stream(1);
  LabellingMethod m3;
  EXPECT_NE(test::error_text([&] { run_method(m3, third, bad); }).find("diagnostics"), std::string::npos);
}

TEST(ComacDiagnostics, TeacherLabelsAreTheScoredPredictionAndTheQueuesAddUp) {
  models::SourceModel src = test::tiny_source(3);
  Rng rng(4);
  data::Frame f = test::random_frame(rng);
  ComacSettings s;
  s.n_q = 32;
  s.n_enq = 8;
  s.tau_cf = 0.0;
  s.p_rs = 0.0;  // every step enqueues target features
  s.resize = {0.5};
  s.rotate = {90};
  ComacMethod m(src, s, 1);
  for (int64_t k = 0; k < 11; ++k) EXPECT_EQ(m.provenance(1).source_share(k), 1.0);
  m.set_diagnostics(true);
  const FrameResult r = m.step(f);
  ag::tape().reset();
  const IntTensor* teacher = nullptr;
  const IntTensor* confident = nullptr;
  for (const auto& [name, labels] : r.analysis_labels) {
    EXPECT_EQ(labels.numel(), f.num_points()) << name;
    if (name == "teacher_3d") teacher = &labels;
    if (name == "confident_3d") confident = &labels;
  }
  ASSERT_TRUE(teacher && confident);
  const IntTensor scored = eval::argmax_rows(r.prob3d);  // predict = teacher: its raw prediction
  for (int64_t i = 0; i < f.num_points(); ++i) ASSERT_EQ((*teacher)[i], scored[i]) << i;
  // Every confident point went into its class's queue, replacing a pseudo-source slot; the
  // slots written this frame (1) have age 0, the initial ones age 1.
  int64_t enqueued = 0;
  for (int64_t i = 0; i < f.num_points(); ++i) enqueued += (*confident)[i] != data::kIgnore;
  ASSERT_GT(enqueued, 0);
  double replaced = 0;
  for (int64_t k = 0; k < 11; ++k) {
    replaced += (1.0 - m.provenance(1).source_share(k)) * 32;
    EXPECT_DOUBLE_EQ(m.provenance(1).mean_age(k, 1), m.provenance(1).source_share(k)) << k;
  }
  EXPECT_NEAR(replaced, static_cast<double>(enqueued), 1e-9);
}
