// The models the gradient baselines hold, from the source model: an adapted model with its
// optimizer (TENT, EATA), and a student with an EMA teacher (Pslabel, xMUDA-pl, MMTTA, CoTTA).
#pragma once
#include <string>

#include "comac/methods/common/adapt_setup.h"
#include "comac/methods/common/modal_optimizer.h"
#include "tensor/random.h"

namespace comac::methods {

// A copy of the source model whose `group` parameters adapt (BN on batch statistics), with
// one Adam per modality.
struct AdaptedModel {
  AdaptedModel(const models::SourceModel& source, ag::ParamGroup group, double lr);
  models::SourceModel model;
  ModalOptimizer opt;
  void save(ag::Checkpoint& ck, const std::string& prefix) const;
  void load(const ag::Checkpoint& ck, const std::string& prefix);
};

// The student (adapted) and its teacher: a frozen copy that changes only by the EMA of the
// student's adapted parameters.
struct TeacherStudent {
  TeacherStudent(const models::SourceModel& source, ag::ParamGroup group, double lr);
  AdaptedModel student;
  models::SourceModel teacher;
  void ema(float lambda) { ema_.update(lambda); }
  // What follows the step: teacher <- EMA of the student (stage "EMA"), then, when rate > 0,
  // CoTTA's stochastic restore of the student towards `source` (stage "restore"). Returns
  // the number of elements restored.
  int64_t ema_then_restore(float lambda, StageTimer& timer, float rate = 0.0f,
                           const models::SourceModel* source = nullptr, Rng* rng = nullptr);
  void save(ag::Checkpoint& ck) const;
  void load(const ag::Checkpoint& ck);

 private:
  EmaPairs ema_;  // teacher <- student, over the student's adapted parameters
};

// A copy of the source model with every parameter frozen (prepare_frozen).
models::SourceModel frozen_clone(const models::SourceModel& source, bool eval_norm = false);

// Both networks of a model under "prefix.net2d" / "prefix.net3d".
void put_model(ag::Checkpoint& ck, const std::string& prefix, const models::SourceModel& m);
void load_model(const ag::Checkpoint& ck, const std::string& prefix, models::SourceModel& m);

}  // namespace comac::methods
