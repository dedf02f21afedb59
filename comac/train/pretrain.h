// Source pre-training (paper section 3.1 and appendix; xMUDA's recipe): both networks trained
// on the simulated source domain (sim-kitti train) with cross-entropy per modality, Adam
// (0.9, 0.999), ten-fold learning-rate decays late in training, xMUDA's augmentations; then
// validation on sim-kitti val (2D, 3D, xM mIoU per class) and the source statistics (eq. 1).
//
// Frames come from the source stream through a shuffle buffer (bounded memory at any preset);
// a batch of B frames is B forwards with their gradients accumulated, then one Adam step per
// modality (batch-norm statistics are per frame). A resumable state is written atomically every
// checkpoint_every iterations; an interrupted run restarts from it.
#pragma once
#include <functional>
#include <string>

#include "comac/eval/segment_eval.h"
#include "comac/models/source_model.h"

namespace comac::train {

struct PretrainProgress {
  int64_t iteration = 0, total = 0;
  double loss2d = 0, loss3d = 0;  // running averages
  double ms_per_iteration = 0, lr = 0;
  bool resumed = false;
};

struct PretrainOptions {
  std::string out_dir;         // state and final checkpoint go here
  bool resume = true;          // continue from out_dir/pretrain_state.ckpt when present
  int64_t iterations = 0;      // > 0 overrides the preset (tests, quick runs)
  int64_t shuffle_buffer = 48;  // frames held for random sampling
  bool validate = true;
  std::function<void(const PretrainProgress&)> progress;  // about every 1% and at the end
};

struct PretrainResult {
  models::SourceModel model;
  eval::ModalityScores validation;
  double seconds = 0;
  int64_t iterations = 0;
  bool resumed = false;
};

PretrainResult pretrain(const models::Preset& preset, const PretrainOptions& opt);

// Scores the model on sim-kitti val (eval-mode norm statistics) and returns per-modality
// confusions over the whole split; also fills model.validation.
eval::ModalityScores validate_source(models::SourceModel& model, int64_t frames_per_sequence);

}  // namespace comac::train
