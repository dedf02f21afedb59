#include "comac/methods/common/modal_optimizer.h"

#include <cmath>

#include "autograd/ops/basic.h"
#include "autograd/tape.h"

namespace comac::methods {

ModalOptimizer::ModalOptimizer(models::SourceModel& student, ag::ParamGroup group, double lr) {
  COMAC_CHECK(lr >= 0 && std::isfinite(lr), "learning rate ", lr, " must be finite and >= 0");
  options_ = ag::AdamOptions{.lr = static_cast<float>(lr)};
  opt_[0] = std::make_unique<ag::Adam>(student.net2d->parameters(group), options_);
  opt_[1] = std::make_unique<ag::Adam>(student.net3d->parameters(group), options_);
}

void ModalOptimizer::set_clip_grad_norm(double max_norm) {
  COMAC_CHECK(max_norm >= 0 && std::isfinite(max_norm), "clip_grad_norm ", max_norm, " must be finite and >= 0");
  clip_ = max_norm;
}

void ModalOptimizer::add_parameters(int m, const std::vector<ag::Parameter*>& extra) {
  COMAC_CHECK(opt_[m]->steps() == 0, "ModalOptimizer::add_parameters after ", opt_[m]->steps(), " steps");
  std::vector<ag::Parameter*> all = opt_[m]->params();
  all.insert(all.end(), extra.begin(), extra.end());
  opt_[m] = std::make_unique<ag::Adam>(all, options_);
}

void ModalOptimizer::update(const ag::Var loss[2], FrameResult& r, int64_t& skipped, StageTimer& timer,
                            const GradHook& hook) {
  ag::Var total;
  for (int m = 0; m < 2; ++m)
    if (loss[m].defined()) total = total.defined() ? ag::add(total, loss[m]) : loss[m];
  if (!total.defined()) return;  // nothing to learn from this frame
  r.loss = total.value()[0];
  auto skip = [&] {
    ag::tape().reset();
    r.skipped = true;
    skipped++;
  };
  if (!std::isfinite(r.loss)) return skip();
  {
    StageTimer::Scope sc(timer, "backward");
    for (auto& o : opt_) o->zero_grad();
    if (total.requires_grad()) ag::tape().backward(total);
    ag::tape().reset();
  }
  StageTimer::Scope sc(timer, "optimizer");
  if (hook)
    for (int m = 0; m < 2; ++m)
      if (loss[m].defined()) r.loss += hook(m);
  // All gradients are checked before any step, so a skip leaves both networks unchanged.
  for (int m = 0; m < 2; ++m)
    if (loss[m].defined() && !opt_[m]->gradients_finite()) return skip();
  if (!std::isfinite(r.loss)) return skip();
  for (int m = 0; m < 2; ++m) {
    if (!loss[m].defined()) continue;
    if (clip_ > 0) opt_[m]->clip_grad_norm(clip_);
    opt_[m]->step();
  }
  r.updated = true;
}

void ModalOptimizer::backward(int m, const ag::Var& loss, StageTimer& timer, ag::DeferredGrads* offload) {
  lane_finite_[m] = false;
  struct Release {  // the helpers go however this ends (no-op after finish)
    ag::DeferredGrads* d;
    ~Release() {
      if (d) d->abandon();
    }
  } release{offload};
  if (!loss.defined()) return;
  StageTimer::Scope sc(timer, "backward");
  if (!std::isfinite(loss.value()[0])) return ag::tape().reset();  // ready_to_step skips
  opt_[m]->zero_grad();
  if (loss.requires_grad()) {
    ag::ScopedDeferredGrads scope(offload);
    ag::tape().backward(loss);
  }
  if (offload) offload->finish();
  ag::tape().reset();
  lane_finite_[m] = opt_[m]->gradients_finite();  // here, while the gradients are in cache
}

bool ModalOptimizer::ready_to_step(const ag::Var loss[2], FrameResult& r, int64_t& skipped) {
  // r.loss as update() sums it: in float, in modality order.
  bool any = false;
  float total = 0.0f;
  for (int m = 0; m < 2; ++m)
    if (loss[m].defined()) {
      total = any ? total + loss[m].value()[0] : loss[m].value()[0];
      any = true;
    }
  if (!any) return false;  // nothing to learn from this frame
  r.loss = total;
  bool ok = std::isfinite(r.loss);
  for (int m = 0; m < 2; ++m)
    if (loss[m].defined() && !lane_finite_[m]) ok = false;
  if (!ok) {
    r.skipped = true;
    skipped++;
    return false;
  }
  r.updated = true;
  return true;
}

void ModalOptimizer::step(int m, StageTimer& timer) {
  StageTimer::Scope sc(timer, "optimizer");
  if (clip_ > 0) opt_[m]->clip_grad_norm(clip_);
  opt_[m]->step();
}

void ModalOptimizer::save(ag::Checkpoint& ck, const std::string& prefix) const {
  ck.put_optimizer(prefix + ".adam2d", *opt_[0]);
  ck.put_optimizer(prefix + ".adam3d", *opt_[1]);
}

void ModalOptimizer::load(const ag::Checkpoint& ck, const std::string& prefix) {
  ck.load_optimizer(prefix + ".adam2d", *opt_[0]);
  ck.load_optimizer(prefix + ".adam3d", *opt_[1]);
}

}  // namespace comac::methods
