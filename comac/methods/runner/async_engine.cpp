#include "comac/methods/runner/async_engine.h"

#include <chrono>

#include "comac/methods/common/adapt_setup.h"
#include "comac/methods/runner/frame_parts.h"
#include "comac/util/trace.h"
#include "tensor/storage.h"
#include "tensor/threads.h"

namespace comac::methods {

namespace {
using Clock = std::chrono::steady_clock;

// Waiting (never on the predicting path on the wall clock, which only polls).
void pause() { std::this_thread::sleep_for(std::chrono::microseconds(100)); }

// The adapting thread's pool. Never freed: the method's state made there (moments, queues)
// outlives the engine, and the pool must outlive it.
StoragePool& adapting_pool() {
  static StoragePool* pool = new StoragePool();
  return *pool;
}
}  // namespace

AsyncEngine::AsyncEngine(Method& adapter, const std::function<std::unique_ptr<Method>()>& make_copy,
                         const AsyncSchedule* follow)
    : adapter_(adapter), plan_(follow) {
  COMAC_CHECK(static_cast<bool>(make_copy), "asynchronous mode: no way to build the predicting copies");
  from_ = adapter_.prediction_state();
  for (int c = 0; c < 3; ++c) {
    copies_[c] = make_copy();
    COMAC_CHECK(copies_[c] && copies_[c]->name() == adapter_.name(), "asynchronous mode: the copy of ",
                adapter_.name(), " is ", copies_[c] ? copies_[c]->name() : "nothing");
    to_[c] = copies_[c]->prediction_state();
    COMAC_CHECK(to_[c].models.size() == from_.models.size() && to_[c].tensors.size() == from_.tensors.size(),
                "asynchronous mode: ", adapter_.name(), " predicts with ", from_.models.size(), " models and ",
                from_.tensors.size(), " tensors, its copy with ", to_[c].models.size(), " and ",
                to_[c].tensors.size());
  }
  republish();
  if (plan_) handed_.resize(plan_->step_frames.size());
  worker_ = std::thread([this] { adapt_loop(); });
}

AsyncEngine::~AsyncEngine() {
  stop_.store(true);
  if (worker_.joinable()) worker_.join();
}

void AsyncEngine::republish() {
  for (int c = 0; c < 3; ++c) {
    copy_prediction(from_, to_[c]);
    version_[c] = steps_done_.load();
  }
}

void AsyncEngine::wait(const std::function<bool()>& done) {
  while (!done()) {
    rethrow_if_failed();
    pause();
  }
}

void AsyncEngine::rethrow_if_failed() {
  if (!failed_.load()) return;
  stop_.store(true);
  if (worker_.joinable()) worker_.join();
  std::rethrow_exception(error_);
}

Method& AsyncEngine::predictor(int64_t g) {
  rethrow_if_failed();
  if (!plan_) {
    weights_.take();  // the newest weights, if new ones were published
  } else {
    const int64_t need = plan_->weights[static_cast<size_t>(g)];
    wait([&] { return version_[weights_.front()] >= need || (weights_.take(), false); });
    COMAC_CHECK(version_[weights_.front()] == need, "asynchronous mode: frame ", g, " needs the weights of ", need,
                " steps; the adapting thread published ", version_[weights_.front()]);
  }
  return *copies_[weights_.front()];
}

void AsyncEngine::hand_over(const data::Frame& f, int64_t g) {
  if (!plan_) {
    const int b = frames_.back();
    frame_slot_[b] = f;
    frame_index_[b] = g;
    frames_.publish();
    return;
  }
  const int64_t done = steps_done_.load(std::memory_order_acquire);
  while (static_cast<int64_t>(released_) < done) handed_[released_++] = data::Frame();
  if (next_step_ < plan_->step_frames.size() && plan_->step_frames[next_step_] == g) {
    handed_[next_step_] = f;
    handed_count_.store(static_cast<int64_t>(++next_step_), std::memory_order_release);
  }
}

void AsyncEngine::drain() {
  if (!plan_)
    wait([&] { return !frames_.fresh() && idle_.load(); });
  else  // taking each version as it comes: the adapting thread shows every one
    wait([&] { return (weights_.take(), steps_done_.load() >= static_cast<int64_t>(next_step_)); });
}

bool AsyncEngine::next_frame(int64_t s, const data::Frame*& f, int64_t& k) {
  if (plan_) {
    if (s >= static_cast<int64_t>(plan_->step_frames.size())) return false;
    while (handed_count_.load(std::memory_order_acquire) <= s) {
      if (stop_.load()) return false;
      pause();
    }
    f = &handed_[static_cast<size_t>(s)];
    k = plan_->step_frames[static_cast<size_t>(s)];
    return true;
  }
  for (;;) {
    if (frames_.fresh()) {
      idle_.store(false);  // before the take: drain() sees one or the other
      frames_.take();
      f = &frame_slot_[frames_.front()];
      k = frame_index_[frames_.front()];
      return true;
    }
    idle_.store(true);
    if (stop_.load()) return false;
    pause();
  }
}

void AsyncEngine::adapt_loop() {
  ScopedThreadCount one_core(1);
  ScopedStoragePool pool(adapting_pool());
  if (trace::on()) trace::name_thread("adapting");
  try {
    const data::Frame* f = nullptr;
    int64_t k = -1;
    for (int64_t s = 0; next_frame(s, f, k); ++s) {
      FrameResult fr;
      double ms = timed_frame(adapter_, *f, fr, true);
      fr = FrameResult();
      // Following a schedule, every version is shown: wait until the last one was taken.
      if (plan_)
        while (weights_.fresh()) {
          if (stop_.load()) return;
          pause();
        }
      const auto t0 = Clock::now();
      {
        StageTimer::Scope sc(adapter_.timer(), "publish");
        const int b = weights_.back();
        copy_prediction(from_, to_[b]);
        version_[b] = s + 1;
        weights_.publish();
      }
      ms += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      step_frames_.push_back(k);
      step_ms_.push_back(ms);
      steps_done_.store(s + 1, std::memory_order_release);
    }
  } catch (...) {
    error_ = std::current_exception();
    failed_.store(true);
  }
  idle_.store(true);
}

}  // namespace comac::methods
