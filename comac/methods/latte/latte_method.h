// Latte (Cao et al., ECCV 2024, "Reliable Spatial-Temporal Voxels for Multi-Modal Test-Time
// Adaptation"; AronCao49/Latte: latte/tta/tools/latte.py, latte/models/hr_module.py), beyond
// the CoMAC paper. Student / EMA teacher per modality (the norm layers' affine parameters
// adapt, BN on batch statistics); the teacher's prediction (before the step) is scored. Per
// frame: ST voxels of the frame and its window (st_voxels.h); the pseudo-label fuses the
// teacher's 2D and 3D predictions per point with weights exp(-ST entropy) of their voxels
// (a voxel above its class's percentile falls back to the point's own entropy), then the
// per-class median filter; loss CE(z^2D, y) + CE(z^3D, y) + consistency * (each modality's
// student voxel means pulled to the other's reliable window voxels, weight exp(-H_other) /
// (exp(-H_other) + exp(-H_own))); one Adam step; teacher <- EMA. docs/baselines.md says where
// the paper, the public code and this one part.
// Settings ("adapt.latte"):
//   lr 1e-4, ema 0.99, window 3, voxel 0.2, range 40, percentile 0.9, consistency 0.3,
//   median_cap 0.9
#pragma once
#include "comac/methods/common/adapted_model.h"
#include "comac/methods/common/method_settings.h"
#include "comac/methods/common/modal_forward.h"
#include "comac/methods/latte/st_voxels.h"

namespace comac::methods {

struct LatteSettings : settings::JsonSettings<LatteSettings> {
  double lr = 1e-4;
  double ema = 0.99;
  int64_t window = 3;  // frames, the current one included (Synthia-to-SemanticKITTI config)
  double voxel = 0.2;
  double range = 40.0;
  double percentile = 0.9;
  double consistency = 0.3;  // lambda_hr_23_trg = lambda_hr_32_trg
  double median_cap = 0.9;
  static const settings::Schema<LatteSettings>& schema();
};

class LatteMethod : public MethodWith<LatteSettings> {
 public:
  LatteMethod(const models::SourceModel& source, const LatteSettings& settings, std::string name = "latte");
  FrameResult step(const data::Frame& frame) override;
  FrameResult predict(const data::Frame& frame) override;
  void save_state(ag::Checkpoint& ck) const override;
  void load_state(const ag::Checkpoint& ck) override;
  std::vector<models::SourceModel*> prediction_models() override { return {&ts_.teacher}; }
  const LatteWindow& window() const { return window_; }

 private:
  // Both modalities' losses of a frame with a camera; fills r.pseudo_label.
  void cross_modal_losses(ag::Var loss[2], FrameResult& r, const data::Frame& f, const ModalOutputs& student);
  TeacherStudent ts_;
  LatteWindow window_;
  sparse::CoordHashTable table_;
  StVoxels st_;
  int64_t frames_ = 0;
};

}  // namespace comac::methods
