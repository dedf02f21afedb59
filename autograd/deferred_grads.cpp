#include "autograd/deferred_grads.h"

#include <algorithm>
#include <thread>

namespace comac::ag {

namespace {
thread_local DeferredGrads* t_deferred = nullptr;
}

DeferredGrads::DeferredGrads() {
  queue_.reserve(256);
  keys_.reserve(256);
}

DeferredGrads::~DeferredGrads() { abandon(); }

void DeferredGrads::reset() {
  std::lock_guard<std::mutex> lock(mu_);
  queue_.clear();
  head_ = 0;
  keys_.clear();
  helped_ = 0;
  finished_.store(false, std::memory_order_release);
}

bool DeferredGrads::seen(const float* key) {
  std::lock_guard<std::mutex> lock(mu_);
  if (std::find(keys_.begin(), keys_.end(), key) != keys_.end()) return true;
  keys_.push_back(key);
  return false;
}

void DeferredGrads::enqueue(Function* f) {
  std::lock_guard<std::mutex> lock(mu_);
  queue_.push_back(f);
}

Function* DeferredGrads::pop() {
  std::lock_guard<std::mutex> lock(mu_);
  if (head_ == queue_.size()) return nullptr;
  running_.fetch_add(1, std::memory_order_acq_rel);
  return queue_[head_++];
}

void DeferredGrads::run(Function* f) {
  struct Done {  // counted done however the task ends
    std::atomic<int>& running;
    ~Done() { running.fetch_sub(1, std::memory_order_acq_rel); }
  } done{running_};
  struct Free {
    Function* f;
    ~Free() { detail::function_free(f); }
  } free{f};
  f->backward(nullptr);
}

void DeferredGrads::run_queued() {
  while (Function* f = pop()) run(f);
  while (running_.load(std::memory_order_acquire) > 0) std::this_thread::yield();
}

void DeferredGrads::finish() {
  run_queued();
  finished_.store(true, std::memory_order_release);
}

void DeferredGrads::abandon() {
  if (finished_.load(std::memory_order_acquire)) return;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (size_t i = head_; i < queue_.size(); ++i) detail::function_free(queue_[i]);
    head_ = queue_.size();
  }
  while (running_.load(std::memory_order_acquire) > 0) std::this_thread::yield();
  finished_.store(true, std::memory_order_release);
}

void DeferredGrads::help() {
  while (!finished_.load(std::memory_order_acquire)) {
    if (Function* f = pop()) {
      run(f);
      helped_.fetch_add(1, std::memory_order_relaxed);
    } else {
      std::this_thread::yield();
    }
  }
}

DeferredGrads* deferred_grads() { return t_deferred; }

ScopedDeferredGrads::ScopedDeferredGrads(DeferredGrads* d) : previous_(t_deferred) { t_deferred = d; }
ScopedDeferredGrads::~ScopedDeferredGrads() { t_deferred = previous_; }

}  // namespace comac::ag
