#include "comac/methods/pslabel/pslabel_method.h"

#include "autograd/ops/softmax.h"
#include "autograd/tape.h"
#include "comac/methods/common/pseudo_label.h"
#include "comac/methods/common/state_io.h"

namespace comac::methods {

void PslabelSettings::read(json::ConfigReader& r) {
  lr = r.number("lr", lr);
  params = r.string("params", params);
  labeller = r.string("labeller", labeller);
  ema = r.number("ema", ema);
  median_cap = r.number("median_cap", median_cap);
  parse_param_group(params, r.where());
  COMAC_CHECK(labeller == "ema" || labeller == "self", r.where(), ": labeller '", labeller,
              "', expected ema or self");
  COMAC_CHECK(ema >= 0 && ema <= 1, r.where(), ": ema ", ema, " outside [0, 1]");
  COMAC_CHECK(median_cap > 0, r.where(), ": median_cap ", median_cap, " must be positive");
}

void PslabelSettings::write(json::Value& v) const {
  v["lr"] = lr;
  v["params"] = params;
  v["labeller"] = labeller;
  v["ema"] = ema;
  v["median_cap"] = median_cap;
}

PslabelSettings PslabelSettings::from_json(const json::Value& v, const std::string& where) {
  PslabelSettings s;
  if (v.is_null()) return s;
  json::ConfigReader r(v, where);
  s.read(r);
  r.finish();
  return s;
}

PslabelMethod::PslabelMethod(const models::SourceModel& source, const PslabelSettings& settings)
    : s_(settings), ts_(source, parse_param_group(settings.params, "pslabel"), settings.lr) {}

FrameResult PslabelMethod::predict(const data::Frame& f) {
  return predict_frame(s_.labeller == "ema" ? ts_.teacher : ts_.student.model, f);
}

FrameResult PslabelMethod::step(const data::Frame& f) {
  const int64_t K = ts_.teacher.preset.net2d.classes;
  if (f.num_points() == 0) return empty_result(K);
  frames_++;
  FrameResult r;
  const bool ema = s_.labeller == "ema";
  if (ema) {
    StageTimer::Scope sc(timer_, "teacher forward");
    ag::NoGradGuard ng;
    set_probabilities(r, forward_modalities(ts_.teacher, f));
  }
  ModalOutputs so = forward_modalities(ts_.student.model, f, timer_, "student forward");
  if (!ema) set_probabilities(r, so);
  ag::Var loss[2];
  {
    StageTimer::Scope sc(timer_, "pseudo-labels");
    r.pseudo_label = median_filtered_labels(cross_modal_mean(r.prob2d, r.prob3d), s_.median_cap);
    for (int m = 0; m < 2; ++m)
      if (so.present[m]) loss[m] = ag::cross_entropy(so.logits(m), r.pseudo_label);
    add_losses(so, loss);
  }
  ts_.student.opt.update(loss, r, skipped_, timer_);
  if (ema) ts_.ema_then_restore(static_cast<float>(s_.ema), timer_);
  return r;
}

json::Value PslabelMethod::settings() const {
  json::Value v = json::Value::object();
  s_.write(v);
  write_settings(v);
  return v;
}

void PslabelMethod::save_state(ag::Checkpoint& ck) const {
  ts_.save(ck);
  save_extra(ck);
  put_counters(ck, name() + ".counters", {frames_, skipped_});
}

void PslabelMethod::load_state(const ag::Checkpoint& ck) {
  ts_.load(ck);
  load_extra(ck);
  auto c = load_counters(ck, name() + ".counters", 2);
  frames_ = c[0];
  skipped_ = c[1];
}

}  // namespace comac::methods
