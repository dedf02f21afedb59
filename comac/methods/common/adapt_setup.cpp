#include "comac/methods/common/adapt_setup.h"

#include "tensor/error.h"

namespace comac::methods {

ag::ParamGroup parse_param_group(const std::string& s, const std::string& where) {
  COMAC_CHECK(s == "all" || s == "bn", where, ": params '", s, "', expected all or bn");
  return s == "all" ? ag::ParamGroup::All : ag::ParamGroup::NormAffine;
}

const char* param_group_name(ag::ParamGroup g) { return g == ag::ParamGroup::All ? "all" : "bn"; }

void read_bn_only_params(json::ConfigReader& r) {
  const std::string params = r.string("params", "bn");
  COMAC_CHECK(params == "bn", r.where(), ": params '", params,
              "': this method adapts the norm layers' affine parameters only (bn)");
}

void prepare_adapted(models::SourceModel& m, ag::ParamGroup group) {
  for (ag::Module* net : {static_cast<ag::Module*>(m.net2d.get()), static_cast<ag::Module*>(m.net3d.get())}) {
    net->set_norm_mode(ag::NormMode::BatchStats);
    net->set_training(false);
    net->set_trainable(group);
  }
}

void prepare_frozen(models::SourceModel& m, bool eval_norm) {
  for (ag::Module* net : {static_cast<ag::Module*>(m.net2d.get()), static_cast<ag::Module*>(m.net3d.get())}) {
    net->set_norm_mode(eval_norm ? ag::NormMode::Eval : ag::NormMode::BatchStats);
    net->set_training(false);
    for (auto& np : net->named_parameters()) np.param->set_requires_grad(false);
  }
}

void ema_update_trainable(ag::Module& teacher, const ag::Module& student, float lambda) {
  COMAC_CHECK(lambda >= 0.0f && lambda <= 1.0f, "ema_update_trainable: lambda ", lambda, " outside [0, 1]");
  auto tp = teacher.named_parameters(), sp = student.named_parameters();
  COMAC_CHECK(tp.size() == sp.size(), "ema_update_trainable: teacher has ", tp.size(), " parameters, student ",
              sp.size());
  const float a = lambda, b = 1.0f - lambda;
  for (size_t i = 0; i < tp.size(); ++i) {
    COMAC_CHECK(tp[i].name == sp[i].name, "ema_update_trainable: parameter '", tp[i].name, "' vs '", sp[i].name, "'");
    if (!sp[i].param->requires_grad()) continue;
    Tensor& t = tp[i].param->value();
    const Tensor& s = sp[i].param->value();
    COMAC_CHECK(t.shape() == s.shape(), "ema_update_trainable: '", tp[i].name, "' is ", t.shape().str(),
                " in the teacher and ", s.shape().str(), " in the student");
    float* tv = t.data();
    const float* sv = s.data();
    for (int64_t j = 0, n = t.numel(); j < n; ++j) tv[j] = a * tv[j] + b * sv[j];
  }
}

void ema_update_trainable(models::SourceModel& teacher, const models::SourceModel& student, float lambda) {
  ema_update_trainable(*teacher.net2d, *student.net2d, lambda);
  ema_update_trainable(*teacher.net3d, *student.net3d, lambda);
}

}  // namespace comac::methods
