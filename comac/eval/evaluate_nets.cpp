#include "comac/eval/evaluate_nets.h"

#include "autograd/ops/softmax.h"
#include "autograd/tape.h"

namespace comac::eval {

FramePrediction predict_frame(models::Net2D* net2d, models::Net3D* net3d, const data::Frame& f) {
  ag::NoGradGuard ng;
  FramePrediction p;
  if (net2d && f.image.defined()) p.prob2d = ag::softmax_probabilities(net2d->forward(f.image, f.pixels).logits.value());
  if (net3d) p.prob3d = ag::softmax_probabilities(net3d->forward(f.points).logits.value());
  return p;
}

std::vector<SequenceScores> evaluate_nets(models::Net2D* net2d, models::Net3D* net3d, data::Stream& stream,
                                          ag::NormMode mode, const std::function<void(const data::Frame&)>& on_frame) {
  if (net2d) net2d->set_norm_mode(mode), net2d->set_training(false);
  if (net3d) net3d->set_norm_mode(mode), net3d->set_training(false);
  std::vector<SequenceScores> out;
  data::Frame f;
  while (stream.next(f)) {
    if (out.empty() || out.back().name != f.sequence) {
      out.emplace_back();
      out.back().name = f.sequence;
    }
    FramePrediction p = predict_frame(net2d, net3d, f);
    score_frame(out.back().scores, p.prob2d, p.prob3d, f.labels);
    out.back().frames++;
    out.back().points += f.num_points();
    if (on_frame) on_frame(f);
  }
  return out;
}

}  // namespace comac::eval
