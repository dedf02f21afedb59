// Both networks of a model on one frame, the 2D one only when the frame has a camera (no
// camera: the 3D network alone), and the FrameResult pieces every baseline fills the same way.
#pragma once
#include "comac/methods/method.h"

namespace comac::methods {

inline constexpr int k2D = 0, k3D = 1;

struct ModalOutputs {
  models::NetOutput out[2];
  bool present[2] = {false, false};
  const ag::Var& logits(int m) const { return out[m].logits; }
};

// With gradients where the parameters take them (the caller sets NoGradGuard for inference).
ModalOutputs forward_modalities(models::SourceModel& model, const data::Frame& f);
// The same, its wall-clock time added to `timer` as `stage`. With a donor, the 3D network runs
// on the voxels and kernel maps the donor's 3D network built for this frame's cloud
// (models::Net3D::forward_on_frame_of: the same bits, the cloud voxelised and mapped once for
// a teacher and its student); an ordinary forward when the donor holds no frame of these points.
ModalOutputs forward_modalities(models::SourceModel& model, const data::Frame& f, StageTimer& timer,
                                const char* stage, models::SourceModel* donor = nullptr);
// Softmax of each present modality's logits into r.prob2d / r.prob3d.
void set_probabilities(FrameResult& r, const ModalOutputs& o);
// A model's prediction of a frame with no adaptation (no gradients recorded); empty frames
// give empty_result.
FrameResult predict_frame(models::SourceModel& model, const data::Frame& f);
// The prediction of a frame with no points: empty [0, C] probabilities, an empty pseudo-label.
FrameResult empty_result(int64_t classes);
// Sum of the defined losses (undefined when none is).
ag::Var sum_losses(const ag::Var& a, const ag::Var& b);

}  // namespace comac::methods
