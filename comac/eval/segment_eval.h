// Scoring a pair of networks on frames: confusion matrices of the 2D, the 3D and the
// cross-modal (xM: argmax of the mean of both softmaxes) predictions, per sequence, and the
// Markdown/JSON tables that print them.
#pragma once
#include <string>
#include <vector>

#include "comac/data/classes.h"
#include "comac/data/frame.h"
#include "comac/eval/confusion.h"
#include "comac/util/json.h"
#include "tensor/tensor.h"

namespace comac::eval {

struct ModalityScores {
  Confusion c2d, c3d, cxm, cpl;  // cpl: a method's pseudo-labels, when it makes them
  explicit ModalityScores(int classes = data::kNumClasses) : c2d(classes), c3d(classes), cxm(classes), cpl(classes) {}
};

struct SequenceScores {
  std::string name;
  int64_t frames = 0, points = 0;
  ModalityScores scores;
};

// Argmax of each row of probabilities or logits [N, C].
IntTensor argmax_rows(const Tensor& x);
// The cross-modal (xM) prediction: the mean of the 2D and 3D probabilities, or the one defined
// (undefined when neither is).
Tensor fused_probabilities(const Tensor& prob2d, const Tensor& prob3d);
// Adds one frame: softmax probabilities of each modality [N, C] (either may be undefined:
// the other alone gives xM), the frame's labels [N].
void score_frame(ModalityScores& s, const Tensor& prob2d, const Tensor& prob3d, const IntTensor& labels);

// True when the modality predicted at least one point (a frame without an image has no 2D).
inline bool has_predictions(const Confusion& c) { return c.total() > 0; }
// Table of mIoU (percent) per sequence, one row per modality, and the average column; n/a
// where a modality predicted nothing (also null in the JSON).
std::string miou_table_markdown(const std::vector<SequenceScores>& seqs, bool with_2d_3d = true);
json::Value scores_json(const std::vector<SequenceScores>& seqs, const data::ClassSet& classes);
// Per-class IoU table of one confusion set (source validation).
std::string class_iou_table_markdown(const ModalityScores& s, const data::ClassSet& classes);

}  // namespace comac::eval
