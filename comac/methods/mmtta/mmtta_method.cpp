#include "comac/methods/mmtta/mmtta_method.h"

#include "autograd/ops/softmax.h"
#include "autograd/tape.h"
#include "comac/methods/common/modal_forward.h"
#include "comac/methods/common/state_io.h"

namespace comac::methods {

MmttaSettings MmttaSettings::from_json(const json::Value& v, const std::string& where, const MmttaSettings& d) {
  MmttaSettings s = d;
  if (v.is_null()) return s;
  json::ConfigReader r(v, where);
  s.lr = r.number("lr", s.lr);
  read_bn_only_params(r);
  s.ema = r.number("ema", s.ema);
  s.ignore = r.number("ignore", s.ignore);
  s.kl_eps = r.number("kl_eps", s.kl_eps);
  s.fusion = r.string("fusion", s.fusion);
  s.restore = r.number("restore", s.restore);
  r.finish();
  COMAC_CHECK(s.ema >= 0 && s.ema <= 1, where, ": ema ", s.ema, " outside [0, 1]");
  COMAC_CHECK(s.kl_eps > 0, where, ": kl_eps ", s.kl_eps, " must be positive");
  COMAC_CHECK(s.fusion == "soft" || s.fusion == "hard", where, ": fusion '", s.fusion, "', expected soft or hard");
  COMAC_CHECK(s.restore >= 0 && s.restore <= 1, where, ": restore ", s.restore, " outside [0, 1]");
  return s;
}

json::Value MmttaSettings::to_json() const {
  json::Value v = json::Value::object();
  v["lr"] = lr;
  v["params"] = "bn";
  v["ema"] = ema;
  v["ignore"] = ignore;
  v["kl_eps"] = kl_eps;
  v["fusion"] = fusion;
  v["restore"] = restore;
  return v;
}

MmttaMethod::MmttaMethod(const models::SourceModel& source, const MmttaSettings& settings, uint64_t seed,
                         std::string name)
    : s_(settings), name_(std::move(name)), ts_(source, ag::ParamGroup::NormAffine, settings.lr),
      source_(settings.restore > 0 ? frozen_clone(source) : models::SourceModel{}), rng_(seed) {}

FrameResult MmttaMethod::predict(const data::Frame& f) {
  return predict_frame(ts_.teacher, f);
}

FrameResult MmttaMethod::step(const data::Frame& f) {
  const int64_t K = ts_.teacher.preset.net2d.classes;
  if (f.num_points() == 0) return empty_result(K);
  frames_++;
  FrameResult r;
  ModalOutputs slow;
  {
    ag::NoGradGuard ng;
    slow = forward_modalities(ts_.teacher, f, timer_, "slow forward");
  }
  set_probabilities(r, slow);
  ModalOutputs fast = forward_modalities(ts_.student.model, f, timer_, "fast forward");
  ag::Var loss[2];
  {
    StageTimer::Scope sc(timer_, "pseudo-labels");
    const float* zf[2] = {nullptr, nullptr};
    const float* zs[2] = {nullptr, nullptr};
    for (int m = 0; m < 2; ++m)
      if (fast.present[m]) {
        zf[m] = fast.logits(m).value().data();
        zs[m] = slow.logits(m).value().data();
      }
    r.pseudo_label = IntTensor::empty({f.num_points()});
    mmtta_pseudo_labels(r.pseudo_label.data(), zf, zs, f.num_points(), K,
                        {.ignore = s_.ignore, .kl_eps = s_.kl_eps, .hard = s_.fusion == "hard"});
    for (int m = 0; m < 2; ++m)
      if (fast.present[m]) loss[m] = ag::cross_entropy(fast.logits(m), r.pseudo_label);
  }
  ts_.student.opt.update(loss, r, skipped_, timer_);
  restored_ += ts_.ema_then_restore(static_cast<float>(s_.ema), timer_, static_cast<float>(s_.restore), &source_, &rng_);
  return r;
}

void MmttaMethod::save_state(ag::Checkpoint& ck) const {
  ts_.save(ck);
  put_rng(ck, name_ + ".rng", rng_);
  put_counters(ck, name_ + ".counters", {frames_, restored_, skipped_});
}

void MmttaMethod::load_state(const ag::Checkpoint& ck) {
  ts_.load(ck);
  load_rng(ck, name_ + ".rng", rng_);
  auto c = load_counters(ck, name_ + ".counters", 3);
  frames_ = c[0];
  restored_ = c[1];
  skipped_ = c[2];
}

}  // namespace comac::methods
