// TENT (Wang et al., ICLR 2021; official code, cf. qinenergy/cotta:cifar/tent.py): the
// norm layers' affine parameters adapt by minimising, per modality, the mean over the points
// of the entropy of the softmax; BN on the frame's own statistics; one Adam step per frame on
// the sum of the two modalities' losses; the prediction scored is that same forward (made
// before the step); never reset.
// Settings ("adapt.tent"): lr 1e-4 (Adam, betas 0.9 / 0.999; a starting point: the paper
// searched the rate per method and did not print it).
#pragma once
#include "comac/util/settings_schema.h"
#include "comac/methods/common/adapted_model.h"
#include "comac/methods/method.h"

namespace comac::methods {

struct TentSettings {
  double lr = 1e-4;
  static const settings::Schema<TentSettings>& schema();  // keys, ranges, help
  static TentSettings from_json(const json::Value& v, const std::string& where);
  json::Value to_json() const;
};

class TentMethod : public Method {
 public:
  TentMethod(const models::SourceModel& source, const TentSettings& settings);
  std::string name() const override { return "tent"; }
  FrameResult step(const data::Frame& frame) override;
  FrameResult predict(const data::Frame& frame) override;
  void save_state(ag::Checkpoint& ck) const override;
  void load_state(const ag::Checkpoint& ck) override;
  json::Value settings() const override { return s_.to_json(); }
  std::vector<models::SourceModel*> prediction_models() override { return {&m_.model}; }
  const models::SourceModel& model() const { return m_.model; }

 private:
  TentSettings s_;
  AdaptedModel m_;
};

}  // namespace comac::methods
