#include "autograd/tape.h"

#include <chrono>
#include <new>

#include "tensor/error.h"

namespace comac::ag {

Var::Var(Tensor value, bool requires_grad) {
  size_t cap = 0;
  StoragePool& pool = StoragePool::current();
  void* mem = pool.allocate(sizeof(Node), &cap);
  n_ = new (mem) Node();
  n_->pool = &pool;
  n_->value = std::move(value);
  n_->requires_grad = requires_grad;
}

Var Var::make(Tensor value, bool requires_grad, const char* op) {
  Var v(std::move(value), requires_grad);
  v.n_->op = op;
  return v;
}

void Var::release() {
  if (n_ && n_->refs.fetch_sub(1, std::memory_order_acq_rel) == 1) {
    StoragePool* pool = n_->pool;
    n_->~Node();
    pool->release(n_, StoragePool::size_class(sizeof(Node)));
  }
  n_ = nullptr;
}

namespace detail {
void* function_alloc(StoragePool& pool, size_t bytes) {
  size_t cap = 0;
  return pool.allocate(bytes, &cap);
}
void function_free(Function* f) {
  size_t cap = StoragePool::size_class(f->size_bytes());
  StoragePool* pool = f->pool;
  f->~Function();
  pool->release(f, cap);
}
}  // namespace detail

Tape::Tape() { fns_.reserve(4096); }
Tape::~Tape() { reset(); }

void Tape::backward(const Var& root) {
  COMAC_CHECK(root.defined(), "backward: undefined root");
  COMAC_CHECK(root.numel() == 1, "backward: the root has shape ", root.shape().str(),
              "; give a seed gradient for a non-scalar root");
  COMAC_CHECK(root.requires_grad(), "backward: the root '", root.op(), "' does not require a gradient");
  root.node()->grad_buffer().fill(1.0f);
  run_reverse();
}

void Tape::backward(const Var& root, const Tensor& seed) {
  COMAC_CHECK(root.defined(), "backward: undefined root");
  check_shape(seed, root.shape(), "backward seed");
  COMAC_CHECK(root.requires_grad(), "backward: the root '", root.op(), "' does not require a gradient");
  root.node()->grad_buffer().copy_from(seed);
  run_reverse();
}

void Tape::run_reverse() {
  NoGradGuard guard;  // backward kernels record nothing
  for (size_t i = fns_.size(); i-- > 0;) {
    Function* f = fns_[i];
    Node* out = f->out.node();
    if (out->grad.defined()) {
      if (OpProfile* p = active_profile()) {
        const auto t0 = std::chrono::steady_clock::now();
        f->backward(out);
        p->add_backward(out->op, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      } else {
        f->backward(out);
      }
    }
    detail::function_free(f);
  }
  fns_.clear();
}

void Tape::reset() {
  for (size_t i = fns_.size(); i-- > 0;) detail::function_free(fns_[i]);
  fns_.clear();
}

Tape& tape() {
  thread_local Tape t;
  return t;
}

}  // namespace comac::ag
