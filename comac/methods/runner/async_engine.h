// The two threads of the asynchronous mode, frame by frame: what comac adapt --async
// (runner/async_runner.h) and the C API's asynchronous adapter drive. The calling thread is
// the predicting one: at each frame's boundary it takes the copy of the method holding the
// newest published weights (or, following a schedule, the schedule's), hands the frame over
// and predicts it. The adapting thread steps the method on the newest frame handed over
// whenever it is free, then copies the models the method predicts with
// (Method::prediction_models) into a free one of three predicting copies and publishes it.
// Hand-overs both ways are lock-free triple buffers (util/triple_index.h); the adapting thread
// allocates from its own storage pool and each thread runs its kernels on one core. Following
// a schedule, the adapting thread steps exactly on its frames and shows every version; the
// predicting thread waits for the version a frame needs.
#pragma once
#include <atomic>
#include <exception>
#include <functional>
#include <memory>
#include <thread>
#include <vector>

#include "comac/methods/method.h"
#include "comac/methods/runner/async_schedule.h"
#include "comac/util/triple_index.h"

namespace comac::methods {

class AsyncEngine {
 public:
  // `make_copy` builds the method again (the predicting copies); `follow` a schedule to follow
  // (checked by the caller), or null for the wall clock. The adapting thread starts here.
  AsyncEngine(Method& adapter, const std::function<std::unique_ptr<Method>()>& make_copy,
              const AsyncSchedule* follow = nullptr);
  ~AsyncEngine();  // stops the adapting thread after its current step
  AsyncEngine(const AsyncEngine&) = delete;
  AsyncEngine& operator=(const AsyncEngine&) = delete;

  // Predicting thread. At frame g's boundary: the copy to predict it with.
  Method& predictor(int64_t g);
  int64_t predictor_steps() const { return version_[weights_.front()]; }  // steps behind its weights
  // Frame g for the adapting thread (a copy of the frame: its tensors are shared, never written).
  void hand_over(const data::Frame& f, int64_t g);
  // Waits until the adapting thread has stepped on what it was handed (and published it).
  void drain();
  // After drain(): every copy gets the adapter's models as they are now (after a state load).
  void republish();
  // The adapting thread's error, rethrown on the predicting one (the engine then stops).
  void rethrow_if_failed();
  bool failed() const { return failed_.load(); }

  // Read after drain().
  const std::vector<int64_t>& step_frames() const { return step_frames_; }
  const std::vector<double>& step_ms() const { return step_ms_; }
  Method& adapter() { return adapter_; }

 private:
  bool next_frame(int64_t s, const data::Frame*& f, int64_t& k);
  void adapt_loop();
  void wait(const std::function<bool()>& done);

  Method& adapter_;
  const AsyncSchedule* plan_;
  std::unique_ptr<Method> copies_[3];
  PredictionState from_, to_[3];
  // Frames to the adapting thread: on the wall clock the newest handed over ...
  TripleIndex frames_;
  data::Frame frame_slot_[3];
  int64_t frame_index_[3] = {};
  // ... or, following a schedule, step s's frame (released by the predicting thread once stepped on).
  std::vector<data::Frame> handed_;
  size_t next_step_ = 0, released_ = 0;
  std::atomic<int64_t> handed_count_{0};
  // Weights to the predicting thread: copy c holds the weights of version_[c] steps.
  TripleIndex weights_;
  int64_t version_[3] = {0, 0, 0};
  std::atomic<int64_t> steps_done_{0};
  std::atomic<bool> idle_{true}, stop_{false}, failed_{false};
  std::exception_ptr error_;
  std::vector<int64_t> step_frames_;  // written by the adapting thread
  std::vector<double> step_ms_;
  std::thread worker_;
};

}  // namespace comac::methods
