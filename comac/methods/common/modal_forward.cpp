#include "comac/methods/common/modal_forward.h"

#include "autograd/ops/basic.h"
#include "autograd/ops/softmax.h"
#include "autograd/tape.h"
#include "comac/eval/segment_eval.h"

namespace comac::methods {

namespace {
ModalOutputs forward_both(models::SourceModel& model, const data::Frame& f, models::SourceModel* donor) {
  ModalOutputs o;
  if (f.image.defined()) {
    o.out[k2D] = model.net2d->forward(f.image, f.pixels);
    o.present[k2D] = true;
  }
  o.out[k3D] = donor ? model.net3d->forward_on_frame_of(*donor->net3d, f.points) : model.net3d->forward(f.points);
  o.present[k3D] = true;
  return o;
}
}  // namespace

ModalOutputs forward_modalities(models::SourceModel& model, const data::Frame& f) {
  return forward_both(model, f, nullptr);
}

ModalOutputs forward_modalities(models::SourceModel& model, const data::Frame& f, StageTimer& timer,
                                const char* stage, models::SourceModel* donor) {
  StageTimer::Scope sc(timer, stage);
  return forward_both(model, f, donor);
}

void set_probabilities(FrameResult& r, const ModalOutputs& o) {
  if (o.present[k2D]) r.prob2d = ag::softmax_probabilities(o.logits(k2D).value());
  if (o.present[k3D]) r.prob3d = ag::softmax_probabilities(o.logits(k3D).value());
}

FrameResult predict_frame(models::SourceModel& model, const data::Frame& f) {
  if (f.num_points() == 0) return empty_result(model.preset.net2d.classes);
  ag::NoGradGuard ng;
  FrameResult r;
  set_probabilities(r, forward_modalities(model, f));
  return r;
}

FrameResult empty_result(int64_t classes) {
  FrameResult r;
  r.prob2d = Tensor::empty({0, classes});
  r.prob3d = Tensor::empty({0, classes});
  r.pseudo_label = IntTensor::empty({0});
  return r;
}

ag::Var sum_losses(const ag::Var& a, const ag::Var& b) {
  if (!a.defined()) return b;
  if (!b.defined()) return a;
  return ag::add(a, b);
}

}  // namespace comac::methods
