// Var: a handle to a reference-counted node holding a value and (when it requires one) a
// gradient. Copying a Var shares the node. Nodes come from the storage pool, so a warm frame
// loop allocates nothing.
#pragma once
#include <atomic>

#include "tensor/tensor.h"

namespace comac::ag {

struct Node {
  Tensor value;
  Tensor grad;  // undefined until a gradient reaches this node
  bool requires_grad = false;
  const char* op = "leaf";
  std::atomic<int> refs{1};
  StoragePool* pool = nullptr;  // the pool it came from (released there)
  // The gradient buffer, zero-initialised on first use: backward kernels accumulate into it.
  Tensor& grad_buffer() {
    if (!grad.defined()) grad = Tensor::zeros(value.shape());
    return grad;
  }
};

class Var {
 public:
  Var() = default;
  // A leaf: a value with no history. requires_grad leaves collect gradients (parameters,
  // gradcheck inputs); the rest are constants.
  explicit Var(Tensor value, bool requires_grad = false);
  Var(const Var& o) : n_(o.n_) { retain(); }
  Var(Var&& o) noexcept : n_(o.n_) { o.n_ = nullptr; }
  Var& operator=(const Var& o) {
    if (o.n_) o.n_->refs.fetch_add(1, std::memory_order_relaxed);
    release();
    n_ = o.n_;
    return *this;
  }
  Var& operator=(Var&& o) noexcept {
    if (this != &o) {
      release();
      n_ = o.n_;
      o.n_ = nullptr;
    }
    return *this;
  }
  ~Var() { release(); }

  bool defined() const { return n_ != nullptr; }
  // Handle semantics (as shared_ptr): a const Var still reaches its mutable node.
  Tensor& value() const { return n_->value; }
  Tensor& grad() const { return n_->grad; }
  Tensor& grad_buffer() const { return n_->grad_buffer(); }
  bool requires_grad() const { return n_ && n_->requires_grad; }
  void set_requires_grad(bool r) const { n_->requires_grad = r; }
  const Shape& shape() const { return n_->value.shape(); }
  int64_t size(int d) const { return n_->value.size(d); }
  int64_t numel() const { return n_->value.numel(); }
  int dim() const { return n_->value.dim(); }
  const char* op() const { return n_->op; }
  Node* node() const { return n_; }
  // Drops the gradient (the next backward starts from zero).
  void zero_grad() const {
    if (n_ && n_->grad.defined()) n_->grad.zero();
  }

  // For the tape: a fresh node with a value and the op that made it.
  static Var make(Tensor value, bool requires_grad, const char* op);

 private:
  void retain() {
    if (n_) n_->refs.fetch_add(1, std::memory_order_relaxed);
  }
  void release();
  Node* n_ = nullptr;
};

}  // namespace comac::ag
