// Weight gradients handed off during a backward (CoMAC's student lanes): a conv's weight
// gradient is a leaf that nothing later in the backward reads, so the thread running the
// backward may queue it and go on down the graph while another thread, one with nothing left
// to do, computes it. Each task writes only its own parameter's gradient; a second task for
// a gradient already queued makes the producer first finish every queued one, so a gradient
// with two contributions gets them in backward order. The same bits as computed in place.
// Tasks live in the storage pool, like the tape's functions: no heap allocation per frame.
#pragma once
#include <atomic>
#include <mutex>
#include <utility>
#include <vector>

#include "autograd/tape.h"

namespace comac::ag {

class DeferredGrads {
 public:
  DeferredGrads();
  ~DeferredGrads();
  DeferredGrads(const DeferredGrads&) = delete;
  DeferredGrads& operator=(const DeferredGrads&) = delete;

  // Before a backward (no helper running): empty, not finished.
  void reset();
  // The producer: queues fn (void()), which writes the gradient at `key` and nothing else.
  template <class Fn>
  void push(const float* key, Fn&& fn) {
    using F = detail::LambdaFunction<Call<std::decay_t<Fn>>>;
    if (seen(key)) {  // a second contribution: the first ones before it, then this one here
      run_queued();
      fn();
      return;
    }
    StoragePool& pool = StoragePool::current();
    F* f = new (detail::function_alloc(pool, sizeof(F))) F(Call<std::decay_t<Fn>>{std::forward<Fn>(fn)});
    f->pool = &pool;
    enqueue(f);
  }
  // The producer, after its backward: runs what is still queued, waits for the tasks helpers
  // are running, then lets the helpers go.
  void finish();
  // The producer's backward failed: drops what is queued, waits for the running tasks, lets
  // the helpers go (no-op after finish).
  void abandon();
  // A helper: runs queued tasks until the producer finished (at once if it has).
  void help();
  int64_t tasks_run_by_helpers() const { return helped_; }  // since the last reset (for tests)

 private:
  template <class Fn>
  struct Call {
    Fn fn;
    void operator()(Node*) { fn(); }
  };
  bool seen(const float* key);  // records the key; true when it was already pushed
  void enqueue(Function* f);
  Function* pop();              // the oldest queued task (null: none); counts it running
  void run(Function* f);        // runs and frees it, then counts it done
  void run_queued();            // every queued task, then waits for the running ones
  std::mutex mu_;
  std::vector<Function*> queue_;
  size_t head_ = 0;
  std::vector<const float*> keys_;
  std::atomic<int> running_{0};
  std::atomic<bool> finished_{true};
  std::atomic<int64_t> helped_{0};
};

// The calling thread's hand-off target during a backward (null: compute in place).
DeferredGrads* deferred_grads();
class ScopedDeferredGrads {
 public:
  explicit ScopedDeferredGrads(DeferredGrads* d);
  ~ScopedDeferredGrads();
  ScopedDeferredGrads(const ScopedDeferredGrads&) = delete;
  ScopedDeferredGrads& operator=(const ScopedDeferredGrads&) = delete;

 private:
  DeferredGrads* previous_;
};

// A backward's weight gradient: fn() now, or queued for the thread's DeferredGrads. fn must
// own (capture by value) every tensor it reads, and write only the gradient at `key`.
template <class Fn>
void weight_grad(const float* key, Fn&& fn) {
  if (DeferredGrads* d = deferred_grads())
    d->push(key, std::forward<Fn>(fn));
  else
    fn();
}

}  // namespace comac::ag
