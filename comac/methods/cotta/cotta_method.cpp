#include "comac/methods/cotta/cotta_method.h"

#include "autograd/ops/softmax.h"
#include "autograd/tape.h"
#include "comac/eval/segment_eval.h"
#include "comac/methods/common/modal_forward.h"
#include "comac/methods/common/state_io.h"
#include "comac/methods/common/view_teacher.h"

namespace comac::methods {

CottaSettings CottaSettings::from_json(const json::Value& v, const std::string& where) {
  CottaSettings s;
  if (v.is_null()) return s;
  json::ConfigReader r(v, where);
  s.lr = r.number("lr", s.lr);
  s.params = r.string("params", s.params);
  s.ema = r.number("ema", s.ema);
  s.restore = r.number("restore", s.restore);
  s.p_th = r.number("p_th", s.p_th);
  s.resize = r.numbers("resize", s.resize);
  s.rotate = r.numbers("rotate", s.rotate);
  r.finish();
  parse_param_group(s.params, where);
  COMAC_CHECK(s.ema >= 0 && s.ema <= 1, where, ": ema ", s.ema, " outside [0, 1]");
  COMAC_CHECK(s.restore >= 0 && s.restore <= 1, where, ": restore ", s.restore, " outside [0, 1]");
  for (double x : s.resize) COMAC_CHECK(x > 0, where, ": resize factor ", x, " must be positive");
  return s;
}

json::Value CottaSettings::to_json() const {
  json::Value v = json::Value::object();
  v["lr"] = lr;
  v["params"] = params;
  v["ema"] = ema;
  v["restore"] = restore;
  v["p_th"] = p_th;
  json::Value a = json::Value::array(), b = json::Value::array();
  for (double x : resize) a.push_back(x);
  for (double x : rotate) b.push_back(x);
  v["resize"] = a;
  v["rotate"] = b;
  return v;
}

CottaMethod::CottaMethod(const models::SourceModel& source, const CottaSettings& settings, uint64_t seed)
    : s_(settings), ts_(source, parse_param_group(settings.params, "cotta"), settings.lr),
      anchor_(frozen_clone(source)), views_{settings.resize, settings.rotate}, rng_(seed) {}

Tensor CottaMethod::target_logits(int m, const data::Frame& f) {
  ag::NoGradGuard ng;
  double confidence;
  {
    StageTimer::Scope sc(timer_, "anchor forward");
    Tensor p = eval::softmax_rows(m == k2D ? anchor_.net2d->forward(f.image, f.pixels).logits.value()
                                           : anchor_.net3d->forward(f.points).logits.value());
    const int64_t n = p.size(0), C = p.size(1);
    double s = 0.0;
    for (int64_t i = 0; i < n; ++i) {
      float best = p[i * C];
      for (int64_t c = 1; c < C; ++c) best = std::max(best, p[i * C + c]);
      s += best;
    }
    confidence = s / static_cast<double>(n);
  }
  const ViewSet& views = views_;
  if (confidence >= s_.p_th || views.count(m) == 0) {
    StageTimer::Scope sc(timer_, "teacher forward");
    return view_forward(ts_.teacher, m, -1, f, views).logits.value();
  }
  StageTimer::Scope sc(timer_, "teacher views");
  augmented_[m]++;
  ViewMean mean;
  for (int v = 0; v < views.count(m); ++v) mean.add(view_forward(ts_.teacher, m, v, f, views).logits.value());
  return mean.mean();
}

FrameResult CottaMethod::predict(const data::Frame& f) {
  const int64_t K = ts_.teacher.preset.net2d.classes;
  if (f.num_points() == 0) return empty_result(K);
  FrameResult r;
  if (f.image.defined()) r.prob2d = eval::softmax_rows(target_logits(k2D, f));
  r.prob3d = eval::softmax_rows(target_logits(k3D, f));
  return r;
}

FrameResult CottaMethod::step(const data::Frame& f) {
  const int64_t K = ts_.teacher.preset.net2d.classes;
  if (f.num_points() == 0) return empty_result(K);
  frames_++;
  FrameResult r = predict(f);
  ModalOutputs so = forward_modalities(ts_.student.model, f, timer_, "student forward");
  ag::Var loss[2];
  for (int m = 0; m < 2; ++m)
    if (so.present[m]) loss[m] = ag::soft_cross_entropy(so.logits(m), m == k2D ? r.prob2d : r.prob3d);
  ts_.student.opt.update(loss, r, skipped_, timer_);
  restored_ += ts_.ema_then_restore(static_cast<float>(s_.ema), timer_, static_cast<float>(s_.restore), &anchor_, &rng_);
  return r;
}

void CottaMethod::save_state(ag::Checkpoint& ck) const {
  ts_.save(ck);
  put_rng(ck, "cotta.rng", rng_);
  put_counters(ck, "cotta.counters", {frames_, restored_, augmented_[0], augmented_[1], skipped_});
}

void CottaMethod::load_state(const ag::Checkpoint& ck) {
  ts_.load(ck);
  load_rng(ck, "cotta.rng", rng_);
  auto c = load_counters(ck, "cotta.counters", 5);
  frames_ = c[0];
  restored_ = c[1];
  augmented_[0] = c[2];
  augmented_[1] = c[3];
  skipped_ = c[4];
}

}  // namespace comac::methods
