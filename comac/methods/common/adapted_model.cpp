#include "comac/methods/common/adapted_model.h"

#include "comac/methods/common/restore.h"

namespace comac::methods {

namespace {
models::SourceModel adapted_clone(const models::SourceModel& source, ag::ParamGroup group) {
  models::SourceModel m = source.clone();
  prepare_adapted(m, group);
  return m;
}
}  // namespace

models::SourceModel frozen_clone(const models::SourceModel& source, bool eval_norm) {
  models::SourceModel m = source.clone();
  prepare_frozen(m, eval_norm);
  return m;
}

void put_model(ag::Checkpoint& ck, const std::string& prefix, const models::SourceModel& m) {
  ck.put_module(prefix + ".net2d", *m.net2d);
  ck.put_module(prefix + ".net3d", *m.net3d);
}

void load_model(const ag::Checkpoint& ck, const std::string& prefix, models::SourceModel& m) {
  ck.load_module(prefix + ".net2d", *m.net2d);
  ck.load_module(prefix + ".net3d", *m.net3d);
}

AdaptedModel::AdaptedModel(const models::SourceModel& source, ag::ParamGroup group, double lr)
    : model(adapted_clone(source, group)), opt(model, group, lr) {}

void AdaptedModel::save(ag::Checkpoint& ck, const std::string& prefix) const {
  put_model(ck, prefix, model);
  opt.save(ck, prefix);
}

void AdaptedModel::load(const ag::Checkpoint& ck, const std::string& prefix) {
  load_model(ck, prefix, model);
  opt.load(ck, prefix);
}

TeacherStudent::TeacherStudent(const models::SourceModel& source, ag::ParamGroup group, double lr)
    : student(source, group, lr), teacher(frozen_clone(source)), ema_(teacher, student.model) {}

int64_t TeacherStudent::ema_then_restore(float lambda, StageTimer& timer, float rate,
                                         const models::SourceModel* source, Rng* rng) {
  {
    StageTimer::Scope sc(timer, "EMA");
    ema(lambda);
  }
  if (rate <= 0.0f) return 0;
  COMAC_CHECK(source && rng, "ema_then_restore: a restore needs the source model and a generator");
  StageTimer::Scope sc(timer, "restore");
  return stochastic_restore(student.model, *source, rate, *rng);
}

void TeacherStudent::save(ag::Checkpoint& ck) const {
  student.save(ck, "student");
  put_model(ck, "teacher", teacher);
}

void TeacherStudent::load(const ag::Checkpoint& ck) {
  student.load(ck, "student");
  load_model(ck, "teacher", teacher);
}

}  // namespace comac::methods
