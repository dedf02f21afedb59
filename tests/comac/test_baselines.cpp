// The baselines on tiny streams: every registered method runs, stays finite, honours the
// guards (no points, no camera; a non-finite loss: test_nonfinite_update.cpp) and resumes bit-identically from its state;
// and each one changes exactly the parameters its rule says.
#include <gtest/gtest.h>

#include <cmath>

#include "autograd/tape.h"
#include "comac/methods/cotta/cotta_method.h"
#include "comac/methods/eata/eata_method.h"
#include "comac/methods/mmtta/mmtta_method.h"
#include "comac/methods/pslabel/pslabel_method.h"
#include "comac/methods/tent/tent_method.h"
#include "comac/methods/xmuda_pl/xmuda_pl_method.h"
#include "kernels/elementwise.h"
#include "tests/comac/method_fixtures.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::methods;

namespace {
bool finite(const Tensor& t) { return !t.defined() || kernels::count_nonfinite(t.data(), t.numel()) == 0; }

struct Snapshot {
  std::vector<std::string> name;
  std::vector<ag::ParamKind> kind;
  std::vector<Tensor> value;
};
Snapshot snapshot(const ag::Module& net) {
  Snapshot s;
  for (auto& np : net.named_parameters()) {
    s.name.push_back(np.name);
    s.kind.push_back(np.param->kind());
    s.value.push_back(np.param->value().clone());
  }
  return s;
}
// Parameters of `net` that differ from the snapshot, split by kind.
struct Changed {
  int norm = 0, other = 0, total = 0;
};
Changed changed(const ag::Module& net, const Snapshot& s) {
  Changed c;
  size_t i = 0;
  for (auto& np : net.named_parameters()) {
    const bool diff = !test::bitwise_equal(np.param->value(), s.value[i]);
    c.total++;
    if (diff) (s.kind[i] == ag::ParamKind::NormAffine ? c.norm : c.other)++;
    ++i;
  }
  return c;
}
bool same_weights(const models::SourceModel& a, const models::SourceModel& b) {
  for (auto nets : {std::pair<const ag::Module*, const ag::Module*>{a.net2d.get(), b.net2d.get()},
                    std::pair<const ag::Module*, const ag::Module*>{a.net3d.get(), b.net3d.get()}}) {
    auto pa = nets.first->named_parameters(), pb = nets.second->named_parameters();
    for (size_t i = 0; i < pa.size(); ++i)
      if (!test::bitwise_equal(pa[i].param->value(), pb[i].param->value())) return false;
  }
  return true;
}

const models::SourceModel& shared_source() {
  static const models::SourceModel src = test::tiny_source(31);
  return src;
}
}  // namespace

// ---------------------------------------------------------------------------------------
// Every method through the registry.

class EveryBaseline : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryBaseline, RunsFiniteAndGuardsEmptyFramesAndMissingCamera) {
  auto m = make_method(GetParam(), shared_source(), json::Value(), 5);
  EXPECT_EQ(m->name(), GetParam());
  Rng rng(40);
  for (int it = 0; it < 3; ++it) {
    FrameResult r = test::step_once(*m, test::random_frame(rng, 250));
    ASSERT_EQ(r.prob2d.shape(), Shape({250, 11}));
    ASSERT_EQ(r.prob3d.shape(), Shape({250, 11}));
    EXPECT_TRUE(finite(r.prob2d) && finite(r.prob3d));
    EXPECT_TRUE(std::isfinite(r.loss));
    for (int64_t i = 0; i < 250; ++i) {
      double s = 0;
      for (int c = 0; c < 11; ++c) s += r.prob3d[i * 11 + c];
      ASSERT_NEAR(s, 1.0, 1e-4);
    }
  }
  FrameResult e = test::step_once(*m, test::random_frame(rng, 0));
  EXPECT_EQ(e.prob3d.size(0), 0);
  EXPECT_FALSE(e.updated);
  FrameResult nc = test::step_once(*m, test::random_frame(rng, 120, 24, 40, false));
  EXPECT_FALSE(nc.prob2d.defined());
  EXPECT_EQ(nc.prob3d.size(0), 120);
  EXPECT_TRUE(finite(nc.prob3d));
  EXPECT_EQ(m->skipped_updates(), 0);
  // settings() is a valid settings object that builds the same method; an unknown key is an error.
  json::Value s = m->settings();
  ASSERT_TRUE(s.is_object());
  auto again = make_method(GetParam(), shared_source(), s, 5);
  EXPECT_EQ(again->settings().dump(-1), s.dump(-1));
  EXPECT_THROW(make_method(GetParam(), shared_source(), json::parse(R"({"no_such_key": 1})"), 5), Error);
}

TEST_P(EveryBaseline, StateRoundTripContinuesBitIdentically) {
  const std::string name = GetParam();
  auto a = make_method(name, shared_source(), json::Value(), 9);
  Rng rng(41);
  std::vector<data::Frame> frames;
  for (int i = 0; i < 4; ++i) frames.push_back(test::random_frame(rng, 200));
  for (int i = 0; i < 4; ++i) frames[i].sequence = i < 2 ? "first" : "second";  // EATA fixes its Fisher
  for (int i = 0; i < 2; ++i) test::step_once(*a, frames[i]);
  ag::Checkpoint ck;
  a->save_state(ck);
  const std::string dir = test::temp_dir("baseline-state-" + name);
  ck.save(dir + "/state.ckpt");
  auto b = make_method(name, shared_source(), json::Value(), 12345);  // another seed: all from the state
  b->load_state(ag::Checkpoint::load(dir + "/state.ckpt"));
  for (int i = 2; i < 4; ++i) {
    FrameResult ra = test::step_once(*a, frames[i]), rb = test::step_once(*b, frames[i]);
    EXPECT_TRUE(test::bitwise_equal(ra.prob2d, rb.prob2d)) << name << " frame " << i;
    EXPECT_TRUE(test::bitwise_equal(ra.prob3d, rb.prob3d)) << name << " frame " << i;
    EXPECT_EQ(ra.loss, rb.loss);
  }
}

// LAME is registered only where comac_lame is built (not in a device build: COMAC_WITH_LAME=OFF).
#if COMAC_TEST_WITH_LAME
#define COMAC_TEST_LAME "lame",
#else
#define COMAC_TEST_LAME
#endif
INSTANTIATE_TEST_SUITE_P(Registry, EveryBaseline,
                         ::testing::Values("source", "pslabel", "tent", COMAC_TEST_LAME "xmuda_pl", "mmtta",
                                           "mmtta_rs", "cotta", "eata", "eta", "latte"),
                         [](const auto& info) { return info.param; });

TEST(Registry, ListsEveryMethodAndRejectsUnknownNames) {
  auto names = method_names();
  for (const char* n : {"source", "pslabel", "tent", COMAC_TEST_LAME "xmuda_pl", "mmtta", "mmtta_rs", "cotta", "eata",
                        "eta", "comac"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  // Latte is beyond the paper: made by name, labelled, but not among Table 1's methods.
  EXPECT_EQ(std::find(names.begin(), names.end(), "latte"), names.end());
  auto extra = beyond_paper_method_names();
  EXPECT_NE(std::find(extra.begin(), extra.end(), "latte"), extra.end());
  EXPECT_EQ(method_note("latte").rfind("beyond the paper", 0), 0u);
  EXPECT_EQ(make_method("latte", shared_source(), json::Value(), 1)->name(), "latte");
  EXPECT_THROW(make_method("bogus", shared_source(), json::Value(), 1), Error);
}

// ---------------------------------------------------------------------------------------
// Which parameters each rule changes.

TEST(Tent, ChangesOnlyNormAffineParametersAndScoresThePreStepForward) {
  TentSettings s;
  s.lr = 1e-2;
  TentMethod m(shared_source(), s);
  Snapshot s2 = snapshot(*m.model().net2d), s3 = snapshot(*m.model().net3d);
  Rng rng(42);
  data::Frame f = test::random_frame(rng);
  FrameResult before = m.predict(f);
  FrameResult r = test::step_once(m, f);
  EXPECT_TRUE(r.updated);
  EXPECT_TRUE(test::bitwise_equal(r.prob3d, before.prob3d));  // scored: the forward before the step
  Changed c2 = changed(*m.model().net2d, s2), c3 = changed(*m.model().net3d, s3);
  EXPECT_GT(c2.norm, 0);
  EXPECT_GT(c3.norm, 0);
  EXPECT_EQ(c2.other + c3.other, 0);
  // TENT's loss is the mean entropy: one more step at this rate lowers it on the same frame.
  FrameResult r2 = test::step_once(m, f);
  EXPECT_LT(r2.loss, r.loss);
}

TEST(Tent, NoCameraLeavesThe2DNetworkAndANonFiniteLossChangesNothing) {
  TentMethod m(shared_source(), TentSettings{});
  Rng rng(43);
  Snapshot s2 = snapshot(*m.model().net2d), s3 = snapshot(*m.model().net3d);
  test::step_once(m, test::random_frame(rng, 100, 24, 40, false));
  EXPECT_EQ(changed(*m.model().net2d, s2).norm + changed(*m.model().net2d, s2).other, 0);
  EXPECT_GT(changed(*m.model().net3d, s3).norm, 0);
  Snapshot t2 = snapshot(*m.model().net2d), t3 = snapshot(*m.model().net3d);
  data::Frame bad = test::random_frame(rng, 100);
  bad.image[7] = NAN;  // an error (test_nonfinite_update.cpp), before any step
  EXPECT_THROW(test::step_once(m, bad), Error);
  EXPECT_EQ(changed(*m.model().net2d, t2).norm + changed(*m.model().net2d, t2).other, 0);
  EXPECT_EQ(changed(*m.model().net3d, t3).norm + changed(*m.model().net3d, t3).other, 0);
}

TEST(Pslabel, FiltersLabelsAdaptsTheStudentAndMovesTheTeacherByEma) {
  PslabelSettings s;
  s.lr = 1e-3;
  PslabelMethod m(shared_source(), s);
  Snapshot st = snapshot(*m.student().net3d), te = snapshot(*m.teacher().net3d);
  Rng rng(44);
  FrameResult r = test::step_once(m, test::random_frame(rng));
  ASSERT_EQ(r.pseudo_label.numel(), 300);
  int ignored = 0;
  for (int64_t i = 0; i < 300; ++i) ignored += r.pseudo_label[i] == -100;
  EXPECT_GT(ignored, 100);  // about half below their class median
  EXPECT_LT(ignored, 200);
  EXPECT_TRUE(r.updated);
  EXPECT_GT(changed(*m.student().net3d, st).other, 0);  // params "all"
  EXPECT_GT(changed(*m.teacher().net3d, te).other, 0);  // EMA 0.99 of the moved student
}

TEST(XmudaPl, AddsTheCrossModalTermToPslabelsLossAndTrainsItsOwnSecondHeads) {
  Rng rng(45);
  data::Frame f = test::random_frame(rng);
  XmudaPlSettings x;
  x.lambda_xm = 0.0;
  XmudaPlMethod none(shared_source(), x, 1);
  PslabelMethod pl(shared_source(), x.pl);
  EXPECT_TRUE(none.own_heads());  // the tiny preset has no dual heads
  const double l0 = test::step_once(none, f).loss, lp = test::step_once(pl, f).loss;
  EXPECT_NEAR(l0, lp, 1e-6 * std::fabs(lp));
  x.lambda_xm = 1.0;
  for (Head2Init init : {Head2Init::Copy, Head2Init::Random}) {
    x.head2_init = init;
    XmudaPlMethod with(shared_source(), x, 1);
    FrameResult r = test::step_once(with, f);
    EXPECT_GT(r.loss, lp + 1e-4) << static_cast<int>(init);  // the KL between disagreeing modalities is positive
    EXPECT_TRUE(r.updated);
  }
  x.xm_heads = XmHeads::Main;
  XmudaPlMethod latte(shared_source(), x, 1);
  EXPECT_FALSE(latte.own_heads());
  EXPECT_GT(test::step_once(latte, f).loss, lp);
}

TEST(XmudaPl, UsesTheCheckpointsSecondHeadsWhenTheNetworksHaveThem) {
  models::Preset p = test::tiny_preset();
  p.net2d.dual_head = p.net3d.dual_head = true;
  models::SourceModel src = models::SourceModel::create(p, 7);
  XmudaPlSettings x;
  x.pl.lr = 1e-2;
  XmudaPlMethod m(src, x, 1);
  EXPECT_FALSE(m.own_heads());
  Snapshot s3 = snapshot(*m.student().net3d);
  Rng rng(51);
  FrameResult r = test::step_once(m, test::random_frame(rng));
  EXPECT_TRUE(r.updated);
  EXPECT_TRUE(std::isfinite(r.loss));
  // The stored second head learns (it is in the network's parameters).
  size_t i = 0;
  bool head2_moved = false;
  for (auto& np : m.student().net3d->named_parameters()) {
    if (np.name.rfind("head2.", 0) == 0) head2_moved |= !test::bitwise_equal(np.param->value(), s3.value[i]);
    ++i;
  }
  EXPECT_TRUE(head2_moved);
}

TEST(Mmtta, FastModelChangesOnlyNormAffineAndRestoreOneBringsItBackToTheSource) {
  MmttaSettings s;
  s.lr = 1e-2;
  s.ignore = 0.0;  // keep every label: random nets disagree a lot
  MmttaMethod m(shared_source(), s, 3);
  Snapshot f3 = snapshot(*m.fast().net3d), f2 = snapshot(*m.fast().net2d);
  Rng rng(46);
  data::Frame f = test::random_frame(rng);
  FrameResult r = test::step_once(m, f);
  EXPECT_TRUE(r.updated);
  Changed c3 = changed(*m.fast().net3d, f3), c2 = changed(*m.fast().net2d, f2);
  EXPECT_GT(c3.norm + c2.norm, 0);
  EXPECT_EQ(c3.other + c2.other, 0);
  EXPECT_EQ(changed(*m.slow().net3d, f3).other, 0);  // the EMA touches only what adapts
  // Restore with probability 1: after the step every adapted element is the source's again,
  // while the slow model has taken the EMA of the updated fast one.
  s.restore = 1.0;
  MmttaMethod rs(shared_source(), s, 3, "mmtta_rs");
  test::step_once(rs, f);
  EXPECT_TRUE(same_weights(rs.fast(), shared_source()));
  EXPECT_FALSE(same_weights(rs.slow(), shared_source()));
  EXPECT_GT(rs.restored(), 0);
  // The default ignore threshold drops inconsistent points.
  MmttaMethod def(shared_source(), MmttaSettings{}, 3);
  FrameResult d = test::step_once(def, f);
  ASSERT_EQ(d.pseudo_label.numel(), 300);
}

TEST(Cotta, ChangesAllWeightsRestoresSomeAndUsesViewsWhenTheAnchorIsUnsure) {
  CottaSettings s;
  s.lr = 1e-2;
  s.restore = 0.0;
  CottaMethod m(shared_source(), s, 4);
  Snapshot w3 = snapshot(*m.student().net3d);
  Rng rng(47);
  data::Frame f = test::random_frame(rng);
  FrameResult r = test::step_once(m, f);
  EXPECT_TRUE(r.updated);
  Changed c = changed(*m.student().net3d, w3);
  EXPECT_GT(c.other, 0);
  EXPECT_GT(c.norm, 0);
  EXPECT_EQ(c.norm + c.other, c.total);  // every weight tensor moved
  // A random tiny model is never 92% confident: the teacher averaged the views.
  EXPECT_EQ(m.augmented_frames(0), 1);
  EXPECT_EQ(m.augmented_frames(1), 1);
  // p_th = 0: always the raw teacher prediction, no views.
  s.p_th = 0.0;
  CottaMethod raw(shared_source(), s, 4);
  FrameResult rr = test::step_once(raw, f);
  EXPECT_EQ(raw.augmented_frames(1), 0);
  EXPECT_FALSE(test::bitwise_equal(rr.prob3d, r.prob3d));
  // Restore at 0.01: some elements go back to their source values; the anchor never moves.
  s.restore = 0.01;
  CottaMethod rs(shared_source(), s, 4);
  Snapshot a3 = snapshot(*rs.anchor().net3d);
  test::step_once(rs, f);
  EXPECT_GT(rs.restored(), 0);
  EXPECT_EQ(changed(*rs.anchor().net3d, a3).norm + changed(*rs.anchor().net3d, a3).other, 0);
  int64_t back = 0;
  auto sp = shared_source().net3d->named_parameters(), mp = rs.student().net3d->named_parameters();
  for (size_t i = 0; i < sp.size(); ++i)
    for (int64_t j = 0; j < sp[i].param->value().numel(); ++j)
      back += sp[i].param->value()[j] == mp[i].param->value()[j];
  EXPECT_GT(back, 0);
}

TEST(Eata, AnAllFilteredFrameMakesNoStepAndAReliableOneAdaptsNormAffineOnly) {
  Rng rng(48);
  data::Frame f = test::random_frame(rng);
  EataSettings none;
  none.e0_factor = 1e-6;  // E0 ~ 0: no point is reliable
  EataMethod m(shared_source(), none, "eta");
  Snapshot s3 = snapshot(*m.model().net3d);
  FrameResult r = test::step_once(m, f);
  EXPECT_FALSE(r.updated);
  EXPECT_EQ(m.last_selection(1).index.numel(), 0);
  EXPECT_EQ(changed(*m.model().net3d, s3).norm + changed(*m.model().net3d, s3).other, 0);
  EataSettings all;
  all.e0_factor = 1.001;  // E0 just above ln C, the largest entropy: every point is reliable
  all.epsilon = 2.0;     // |cos| < 2 always: nothing is redundant
  all.lr = 1e-2;
  EataMethod a(shared_source(), all, "eta");
  FrameResult ra = test::step_once(a, f);
  EXPECT_TRUE(ra.updated);
  EXPECT_EQ(a.last_selection(1).index.numel(), 300);
  Changed c = changed(*a.model().net3d, s3);
  EXPECT_GT(c.norm, 0);
  EXPECT_EQ(c.other, 0);
}

TEST(Eata, FisherFromTheFirstSequenceThenTheRegulariserActs) {
  EataSettings s;
  s.e0_factor = 1.001;
  s.epsilon = 2.0;
  s.lr = 1e-2;
  EataMethod eata(shared_source(), s, "eata");
  EataSettings e = s;
  e.fisher = false;
  EataMethod eta(shared_source(), e, "eta");
  Rng rng(49);
  std::vector<data::Frame> frames;
  for (int i = 0; i < 4; ++i) {
    frames.push_back(test::random_frame(rng));
    frames.back().sequence = i < 3 ? "A" : "B";
  }
  for (int i = 0; i < 3; ++i) {
    FrameResult ra = test::step_once(eata, frames[i]), rb = test::step_once(eta, frames[i]);
    EXPECT_TRUE(test::bitwise_equal(ra.prob3d, rb.prob3d));  // the same adaptation while collecting
    EXPECT_EQ(ra.loss, rb.loss);
  }
  EXPECT_FALSE(eata.fisher_fixed());
  EXPECT_EQ(eata.fisher_frames(0), 3);
  EXPECT_EQ(eata.fisher_frames(1), 3);
  FrameResult ra = test::step_once(eata, frames[3]), rb = test::step_once(eta, frames[3]);
  EXPECT_TRUE(eata.fisher_fixed());
  double total = 0;
  for (int m = 0; m < 2; ++m)
    for (const Tensor& F : eata.fisher(m))
      for (int64_t j = 0; j < F.numel(); ++j) {
        ASSERT_TRUE(std::isfinite(F[j]) && F[j] >= 0);
        total += F[j];
      }
  EXPECT_GT(total, 0);
  EXPECT_TRUE(test::bitwise_equal(ra.prob3d, rb.prob3d));  // scored before the step
  EXPECT_GT(ra.loss, rb.loss);  // beta sum F (theta - theta_0)^2 > 0 once adapted
  EXPECT_FALSE(same_weights(eata.model(), eta.model()));
}
