// Runs a network pair without adaptation over a stream and scores it per sequence (the
// "Source" row of the paper's Table 1, and the source validation).
#pragma once
#include <functional>
#include <vector>

#include "autograd/nn/module.h"
#include "comac/data/stream.h"
#include "comac/eval/segment_eval.h"
#include "comac/models/net2d.h"
#include "comac/models/net3d.h"

namespace comac::eval {

// Probabilities [N, C] of each modality for a frame, under no-grad. Either net may be null;
// a frame without an image gets no 2D prediction.
struct FramePrediction {
  Tensor prob2d, prob3d;
};
FramePrediction predict_frame(models::Net2D* net2d, models::Net3D* net3d, const data::Frame& f);

// `mode`: norm statistics used (Eval: running, BatchStats: the frame's own).
std::vector<SequenceScores> evaluate_nets(models::Net2D* net2d, models::Net3D* net3d, data::Stream& stream,
                                          ag::NormMode mode,
                                          const std::function<void(const data::Frame&)>& on_frame = nullptr);

}  // namespace comac::eval
