#include "autograd/nn/module.h"

#include "tensor/error.h"

namespace comac::ag {

void Parameter::init(Tensor value, ParamKind kind) {
  var_ = Var(std::move(value), true);
  kind_ = kind;
}

void Module::register_parameter(const std::string& name, Parameter* p) {
  COMAC_CHECK(!cached_, "Module: parameter '", name, "' registered after the parameter list was taken");
  params_.push_back({name, p});
}
void Module::register_buffer(const std::string& name, Tensor* t) {
  COMAC_CHECK(!cached_, "Module: buffer '", name, "' registered after the buffer list was taken");
  buffers_.push_back({name, t});
}
void Module::register_module(const std::string& name, Module* m) {
  COMAC_CHECK(!cached_, "Module: child '", name, "' registered after the parameter list was taken");
  children_.push_back({name, m});
}

void Module::collect_params(const std::string& prefix, std::vector<NamedParam>& out) const {
  for (auto& [n, p] : params_) out.push_back({prefix + n, p});
  for (auto& [n, m] : children_) m->collect_params(prefix + n + ".", out);
}

void Module::collect_buffers(const std::string& prefix, std::vector<NamedBuffer>& out) const {
  for (auto& [n, t] : buffers_) out.push_back({prefix + n, t});
  for (auto& [n, m] : children_) m->collect_buffers(prefix + n + ".", out);
}

std::vector<Module::NamedParam> Module::named_parameters() const {
  std::vector<NamedParam> out;
  collect_params("", out);
  return out;
}

std::vector<Parameter*> Module::parameters(ParamGroup group) const {
  std::vector<Parameter*> out;
  for (auto& np : named_parameters())
    if (group == ParamGroup::All || np.param->kind() == ParamKind::NormAffine) out.push_back(np.param);
  return out;
}

std::vector<Module::NamedBuffer> Module::named_buffers() const {
  std::vector<NamedBuffer> out;
  collect_buffers("", out);
  return out;
}

const std::vector<Parameter*>& Module::parameter_list() const {
  if (!cached_) {
    for (auto& np : named_parameters()) param_cache_.push_back(np.param);
    for (auto& nb : named_buffers()) buffer_cache_.push_back(nb.tensor);
    cached_ = true;
  }
  return param_cache_;
}

const std::vector<Tensor*>& Module::buffer_list() const {
  parameter_list();
  return buffer_cache_;
}

int64_t Module::num_parameters() const {
  int64_t n = 0;
  for (auto& np : named_parameters()) n += np.param->value().numel();
  return n;
}

void Module::set_norm_mode(NormMode mode, float mix_momentum) {
  COMAC_CHECK(mode != NormMode::Mix || (mix_momentum > 0.0f && mix_momentum <= 1.0f),
              "set_norm_mode: Mix needs a momentum in (0, 1], got ", mix_momentum);
  norm_mode_ = mode;
  mix_momentum_ = mix_momentum;
  for (auto& c : children_) c.second->set_norm_mode(mode, mix_momentum);
}

void Module::set_training(bool on) {
  training_ = on;
  for (auto& c : children_) c.second->set_training(on);
}

void Module::set_trainable(ParamGroup group) {
  for (auto& np : named_parameters())
    np.param->set_requires_grad(group == ParamGroup::All || np.param->kind() == ParamKind::NormAffine);
}

void Module::zero_grad() {
  for (auto& np : named_parameters())
    if (np.param->has_grad()) np.param->grad().zero();
}

void Module::copy_state_from(const Module& other) {
  auto mine = named_parameters(), theirs = other.named_parameters();
  COMAC_CHECK(mine.size() == theirs.size(), "copy_state_from: ", mine.size(), " parameters vs ",
              theirs.size());
  for (size_t i = 0; i < mine.size(); ++i) {
    COMAC_CHECK(mine[i].name == theirs[i].name, "copy_state_from: parameter ", i, " is '", mine[i].name,
                "' here and '", theirs[i].name, "' in the source");
    mine[i].param->value().copy_from(theirs[i].param->value());
  }
  auto mb = named_buffers(), tb = other.named_buffers();
  COMAC_CHECK(mb.size() == tb.size(), "copy_state_from: ", mb.size(), " buffers vs ", tb.size());
  for (size_t i = 0; i < mb.size(); ++i) {
    COMAC_CHECK(mb[i].name == tb[i].name, "copy_state_from: buffer ", i, " is '", mb[i].name,
                "' here and '", tb[i].name, "' in the source");
    mb[i].tensor->copy_from(*tb[i].tensor);
  }
}

}  // namespace comac::ag
