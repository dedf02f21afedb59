// Module: named parameters, buffers (running statistics) and child modules, recursively.
// Parameters carry a kind so that a method can adapt all of them or only the norm affine
// ones (TENT, EATA, MMTTA). Norm mode and training mode are set on a whole tree.
#pragma once
#include <string>
#include <vector>

#include "autograd/var.h"

namespace comac::ag {

enum class ParamKind { Weight, Bias, NormAffine };
enum class ParamGroup { All, NormAffine };

class Parameter {
 public:
  Parameter() = default;
  Parameter(const Parameter&) = delete;
  Parameter& operator=(const Parameter&) = delete;
  void init(Tensor value, ParamKind kind);
  bool defined() const { return var_.defined(); }
  Var& var() { return var_; }
  const Var& var() const { return var_; }
  Tensor& value() { return var_.value(); }
  const Tensor& value() const { return var_.value(); }
  Tensor& grad() { return var_.grad_buffer(); }  // zero-initialised on first use
  bool has_grad() const { return var_.grad().defined(); }
  ParamKind kind() const { return kind_; }
  bool requires_grad() const { return var_.requires_grad(); }
  void set_requires_grad(bool r) { var_.set_requires_grad(r); }

 private:
  Var var_;
  ParamKind kind_ = ParamKind::Weight;
};

// Norm layers: Train = batch statistics, running statistics updated; Eval = running
// statistics; BatchStats = batch statistics, running statistics left untouched (test time);
// Mix = the batch's statistics folded into the running ones first (with the mode's own
// momentum, set_norm_mode), then the running ones, constants for the gradient: a running mix
// of source and target statistics, as robust-BN test-time methods do.
enum class NormMode { Train, Eval, BatchStats, Mix };
// Whether the layer normalises with the batch's own statistics (and differentiates them).
inline bool normalises_with_batch(NormMode m) { return m == NormMode::Train || m == NormMode::BatchStats; }

class Module {
 public:
  Module() = default;
  Module(const Module&) = delete;
  Module& operator=(const Module&) = delete;
  virtual ~Module() = default;

  struct NamedParam {
    std::string name;
    Parameter* param;
  };
  struct NamedBuffer {
    std::string name;
    Tensor* tensor;
  };
  std::vector<NamedParam> named_parameters() const;
  std::vector<Parameter*> parameters(ParamGroup group = ParamGroup::All) const;
  std::vector<NamedBuffer> named_buffers() const;
  // The same lists without names, built once (the module tree is fixed after construction):
  // what a per-frame loop (EMA, restore) walks without allocating.
  const std::vector<Parameter*>& parameter_list() const;
  const std::vector<Tensor*>& buffer_list() const;
  int64_t num_parameters() const;

  // mix_momentum: the batch's weight in the running statistics under NormMode::Mix, in (0, 1].
  void set_norm_mode(NormMode mode, float mix_momentum = 0.0f);
  NormMode norm_mode() const { return norm_mode_; }
  float mix_momentum() const { return mix_momentum_; }
  // Training mode switches dropout on.
  void set_training(bool on);
  bool training() const { return training_; }
  // Which parameters take gradients (the others are frozen constants in forward).
  void set_trainable(ParamGroup group);
  void zero_grad();
  // Copies every parameter and buffer value from a module of the same architecture; a name
  // or shape that differs is a comac::Error naming it.
  void copy_state_from(const Module& other);

 protected:
  void register_parameter(const std::string& name, Parameter* p);
  void register_buffer(const std::string& name, Tensor* t);
  void register_module(const std::string& name, Module* m);

 private:
  void collect_params(const std::string& prefix, std::vector<NamedParam>& out) const;
  void collect_buffers(const std::string& prefix, std::vector<NamedBuffer>& out) const;
  std::vector<std::pair<std::string, Parameter*>> params_;
  std::vector<std::pair<std::string, Tensor*>> buffers_;
  std::vector<std::pair<std::string, Module*>> children_;
  NormMode norm_mode_ = NormMode::Train;
  float mix_momentum_ = 0.0f;
  bool training_ = true;
  mutable std::vector<Parameter*> param_cache_;
  mutable std::vector<Tensor*> buffer_cache_;
  mutable bool cached_ = false;
};

}  // namespace comac::ag
