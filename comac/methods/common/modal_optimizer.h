// The guarded update every gradient baseline ends its frame with: one Adam per modality over
// a parameter group (so a modality without a loss this frame, e.g. the 2D net of a frame with
// no camera or an EATA modality whose filters kept nothing, is not moved by its momentum),
// one backward of the summed losses, then a step of each modality that had a loss. A
// non-finite loss or any non-finite gradient changes nothing: the update is skipped and counted.
#pragma once
#include <functional>
#include <memory>
#include <string>

#include "autograd/deferred_grads.h"
#include "autograd/optim/optimizer.h"
#include "comac/methods/method.h"
#include "comac/util/stage_timer.h"

namespace comac::methods {

class ModalOptimizer {
 public:
  ModalOptimizer(models::SourceModel& student, ag::ParamGroup group, double lr);

  // Called between backward and the steps for each modality about to step: adds to its
  // gradients (EATA's Fisher term) and returns the loss value it adds.
  using GradHook = std::function<double(int modality)>;
  // loss[m]: modality m's loss (undefined: none, that modality does not step). Fills r.loss,
  // r.updated / r.skipped and counts a skipped update in `skipped`.
  void update(const ag::Var loss[2], FrameResult& r, int64_t& skipped, StageTimer& timer, const GradHook& hook = {});

  // The same update split by modality, for lanes that run side by side (CoMAC's student
  // jobs): each modality's graph is on the tape of the thread that recorded it, so each lane
  // runs its own backward there; then, after every lane, one guard and the steps. The same
  // bits as update() (without a hook). backward(m) touches modality m's state only.
  // With `offload`, the convs' weight gradients go to it for helpers to share (finished here).
  void backward(int m, const ag::Var& loss, StageTimer& timer, ag::DeferredGrads* offload = nullptr);
  // After every lane's backward: fills r.loss, and false (the update skipped: r.skipped,
  // `skipped` counted) when the summed loss or a stepping modality's gradient is not finite.
  bool ready_to_step(const ag::Var loss[2], FrameResult& r, int64_t& skipped);
  // Modality m's clipped Adam step, after ready_to_step; touches modality m's state only.
  void step(int m, StageTimer& timer);

  // > 0: each modality's gradient is scaled to at most this L2 norm before its step (each
  // network on its own; CoMAC's clip_grad_norm). 0: off.
  void set_clip_grad_norm(double max_norm);

  // Extends modality m's parameter list (xMUDA-pl's own second heads); only before a step.
  void add_parameters(int m, const std::vector<ag::Parameter*>& extra);
  ag::Adam& adam(int m) { return *opt_[m]; }
  void save(ag::Checkpoint& ck, const std::string& prefix) const;
  void load(const ag::Checkpoint& ck, const std::string& prefix);

 private:
  ag::AdamOptions options_;
  double clip_ = 0.0;
  std::unique_ptr<ag::Adam> opt_[2];
  bool lane_finite_[2] = {false, false};  // backward(m)'s gradient check
};

}  // namespace comac::methods
