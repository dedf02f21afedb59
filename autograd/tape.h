// Tape-based reverse mode. Every op run with gradients enabled and an input that requires
// one records a Function (its backward) on the calling thread's tape; creation order is a
// topological order, so backward() runs the tape in reverse. Each Function is destroyed as
// soon as it has run, releasing the activations it kept. Under a NoGradGuard nothing is
// recorded and intermediate values die with their Vars (the teacher's views cost no memory
// after use).
#pragma once
#include <utility>
#include <vector>

#include "autograd/profile.h"
#include "autograd/var.h"

namespace comac::ag {

class Function {
 public:
  virtual ~Function() = default;
  // Reads out's gradient and accumulates into the inputs' gradients.
  virtual void backward(Node* out) = 0;
  virtual size_t size_bytes() const = 0;
  Var out;
  StoragePool* pool = nullptr;  // the pool it came from (freed there)
};

namespace detail {
void* function_alloc(StoragePool& pool, size_t bytes);
void function_free(Function* f);
template <class Fn>
class LambdaFunction final : public Function {
 public:
  explicit LambdaFunction(Fn&& fn) : fn_(std::move(fn)) {}
  void backward(Node* out) override { fn_(out); }
  size_t size_bytes() const override { return sizeof(*this); }

 private:
  Fn fn_;
};
}  // namespace detail

class Tape {
 public:
  Tape();
  ~Tape();
  Tape(const Tape&) = delete;
  Tape& operator=(const Tape&) = delete;

  bool grad_enabled() const { return grad_enabled_; }
  void set_grad_enabled(bool on) { grad_enabled_ = on; }

  // Records `backward` (a callable void(Node* out)) for the output `out`.
  template <class Fn>
  void record(const Var& out, Fn&& backward) {
    using F = detail::LambdaFunction<std::decay_t<Fn>>;
    StoragePool& pool = StoragePool::current();
    void* mem = detail::function_alloc(pool, sizeof(F));
    F* f = new (mem) F(std::forward<Fn>(backward));
    f->pool = &pool;
    f->out = out;
    fns_.push_back(f);
  }

  // Seeds d(root) = 1 (root must hold one element) and runs the tape in reverse.
  void backward(const Var& root);
  // Seeds d(root) = seed (same shape as root).
  void backward(const Var& root, const Tensor& seed);
  // Drops every recorded function (and the activations they keep) without running them.
  void reset();
  size_t size() const { return fns_.size(); }

 private:
  void run_reverse();
  std::vector<Function*> fns_;
  bool grad_enabled_ = true;
};

// The calling thread's tape.
Tape& tape();

// Disables recording in its scope (inference, the teacher, EMA).
class NoGradGuard {
 public:
  NoGradGuard() : prev_(tape().grad_enabled()) { tape().set_grad_enabled(false); }
  ~NoGradGuard() { tape().set_grad_enabled(prev_); }
  NoGradGuard(const NoGradGuard&) = delete;
  NoGradGuard& operator=(const NoGradGuard&) = delete;

 private:
  bool prev_;
};

// True when gradients are on and any input requires one: the op must record.
inline bool needs_grad(std::initializer_list<const Var*> inputs) {
  if (!tape().grad_enabled()) return false;
  for (const Var* v : inputs)
    if (v->requires_grad()) return true;
  return false;
}

// The one path for every differentiable op: wraps the forward result in a Var, and records
// the backward when needed. `backward` is void(Node* out); it must only accumulate into
// inputs that require a gradient.
template <class Fn>
Var make_result(const char* op, Tensor value, bool requires_grad, Fn&& backward) {
  if (OpProfile* p = active_profile()) p->charge_forward(op);
  Var out = Var::make(std::move(value), requires_grad, op);
  if (requires_grad) tape().record(out, std::forward<Fn>(backward));
  return out;
}

}  // namespace comac::ag
