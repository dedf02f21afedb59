#include "comac/methods/runner/async_runner.h"

#include <atomic>
#include <chrono>
#include <exception>
#include <thread>

#include "comac/methods/common/adapt_setup.h"
#include "comac/methods/runner/collapse_guard.h"
#include "comac/methods/runner/frame_parts.h"
#include "comac/util/triple_index.h"
#include "tensor/storage.h"
#include "tensor/threads.h"

namespace comac::methods {

namespace {
using Clock = std::chrono::steady_clock;
using Models = std::vector<models::SourceModel*>;

// Waiting (never on the predicting path of a wall-clock run, which only polls).
void pause() { std::this_thread::sleep_for(std::chrono::microseconds(100)); }

// The adapting thread's pool. Never freed: the method's state made there (moments, queues)
// outlives the run, and the pool must outlive it.
StoragePool& adapting_pool() {
  static StoragePool* pool = new StoragePool();
  return *pool;
}

// What the two threads share. Each slot array is owned by the side its triple buffer says.
struct Shared {
  bool follow = false;          // a given schedule, or the wall clock
  const AsyncSchedule* plan = nullptr;
  // Frames to the adapting thread: on the wall clock the newest handed over ...
  TripleIndex frames;
  const data::Frame* frame_slot[3] = {};
  int64_t frame_index[3] = {};
  // ... or, following a schedule, step s's frame.
  std::vector<const data::Frame*> handed;
  std::atomic<int64_t> handed_count{0};
  // Weights to the predicting thread: copy k holds the weights of version[k] steps.
  TripleIndex weights;
  Models to[3];
  int64_t version[3] = {0, 0, 0};
  std::atomic<int64_t> steps_done{0};
  std::atomic<bool> idle{true}, stop{false}, failed{false};
  std::exception_ptr error;
  // Written by the adapting thread, read after it ended.
  std::vector<int64_t> step_frames;
  std::vector<double> step_ms;
};

// The adapting thread: the next frame (false: the run is over).
bool next_frame(Shared& sh, int64_t s, const data::Frame*& f, int64_t& k) {
  if (sh.follow) {
    if (s >= static_cast<int64_t>(sh.plan->step_frames.size())) return false;
    while (sh.handed_count.load(std::memory_order_acquire) <= s) {
      if (sh.stop.load()) return false;
      pause();
    }
    f = sh.handed[static_cast<size_t>(s)];
    k = sh.plan->step_frames[static_cast<size_t>(s)];
    return true;
  }
  for (;;) {
    if (sh.frames.fresh()) {
      sh.idle.store(false);  // before the take: the predicting thread's end-of-drive wait sees one or the other
      sh.frames.take();
      f = sh.frame_slot[sh.frames.front()];
      k = sh.frame_index[sh.frames.front()];
      return true;
    }
    sh.idle.store(true);
    if (sh.stop.load()) return false;
    pause();
  }
}

void adapt_loop(Method& adapter, Shared& sh) {
  ScopedThreadCount one_core(1);
  ScopedStoragePool pool(adapting_pool());
  if (trace::on()) trace::name_thread("adapting");
  try {
    const Models from = adapter.prediction_models();
    const data::Frame* f = nullptr;
    int64_t k = -1;
    for (int64_t s = 0; next_frame(sh, s, f, k); ++s) {
      FrameResult fr;
      double ms = timed_frame(adapter, *f, fr, true);
      fr = FrameResult();
      // Following a schedule, every version is shown: wait until the last one was taken.
      if (sh.follow)
        while (sh.weights.fresh()) {
          if (sh.stop.load()) return;
          pause();
        }
      const auto t0 = Clock::now();
      {
        StageTimer::Scope sc(adapter.timer(), "publish");
        const int b = sh.weights.back();
        for (size_t i = 0; i < from.size(); ++i) copy_weights_and_buffers(*from[i], *sh.to[b][i]);
        sh.version[b] = s + 1;
        sh.weights.publish();
      }
      ms += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      sh.step_frames.push_back(k);
      sh.step_ms.push_back(ms);
      sh.steps_done.store(s + 1, std::memory_order_release);
    }
  } catch (...) {
    sh.error = std::current_exception();
    sh.failed.store(true);
  }
  sh.idle.store(true);
}

// The predicting thread waits (the end of a drive, or a schedule's next version).
void wait_for(const Shared& sh, const std::function<bool()>& done) {
  while (!done()) {
    if (sh.failed.load()) return;
    pause();
  }
}
}  // namespace

RunResult run_async(Method& adapter, data::Stream& stream, const RunOptions& opt) {
  COMAC_CHECK(opt.realtime_hz > 0, "asynchronous run: needs the sensor rate (--realtime HZ)");
  COMAC_CHECK(static_cast<bool>(opt.make_copy), "asynchronous run: no way to build the predicting copies");
  COMAC_CHECK(opt.state_dir.empty() && !opt.rebuild && !opt.e_test && !opt.diagnostics,
              "asynchronous run: a resumable state, the collapse guard, E-Test and diagnostics are not supported "
              "with --async (the other thread's work is not in them)");
  COMAC_CHECK(!(opt.use_schedule && opt.use_cost_profile), "asynchronous run: a schedule or a cost profile, not both");
  const double period_ms = 1000.0 / opt.realtime_hz;
  const int64_t total = stream.total_frames();
  Shared sh;
  sh.follow = opt.use_schedule || opt.use_cost_profile;
  AsyncSchedule plan;
  if (opt.use_cost_profile) {
    std::vector<int64_t> lengths;
    for (const auto& s : stream.sequences()) lengths.push_back(s.frames);
    plan = plan_async(lengths, opt.realtime_hz, opt.cost_profile);
  } else if (opt.use_schedule) {
    plan = opt.schedule;
  }
  if (sh.follow) plan.check(total, "asynchronous run: the schedule");
  sh.plan = &plan;
  sh.handed.assign(plan.step_frames.size(), nullptr);

  // Three predicting copies, each with the adapter's weights now.
  const Models from = adapter.prediction_models();
  std::unique_ptr<Method> copies[3];
  for (int c = 0; c < 3; ++c) {
    copies[c] = opt.make_copy();
    COMAC_CHECK(copies[c] && copies[c]->name() == adapter.name(), "asynchronous run: the copy of ", adapter.name(),
                " is ", copies[c] ? copies[c]->name() : "nothing");
    sh.to[c] = copies[c]->prediction_models();
    COMAC_CHECK(sh.to[c].size() == from.size(), "asynchronous run: ", adapter.name(), " predicts with ", from.size(),
                " models, its copy with ", sh.to[c].size());
    for (size_t i = 0; i < from.size(); ++i) copy_weights_and_buffers(*from[i], *sh.to[c][i]);
  }

  RunResult res;
  res.method = adapter.name();
  res.settings = adapter.settings();
  res.frame_miou.reserve(static_cast<size_t>(total));
  res.frame_entropy.reserve(static_cast<size_t>(total));
  res.frame_sequence.reserve(static_cast<size_t>(total));
  AsyncSchedule taken;
  taken.weights.reserve(static_cast<size_t>(total));
  std::vector<double> latency, predict_ms;
  latency.reserve(static_cast<size_t>(total));
  predict_ms.reserve(static_cast<size_t>(total));
  StageTimer predicting;
  uint64_t predicting_blocks = 0;
  eval::ModalityScores one;
  const auto run_t0 = Clock::now();

  std::thread worker(adapt_loop, std::ref(adapter), std::ref(sh));
  try {
    ScopedThreadCount one_core(1);
    int64_t g = 0;          // frames so far in the stream
    int64_t drives = 0;
    size_t next_step = 0;   // following a schedule: the next step's frame to hand over
    std::vector<data::Frame> drive;
    data::Frame next;
    bool more = stream.next(next);
    while (more && !sh.failed.load()) {
      // The whole sequence is recorded before its clock starts: the sensor costs the device nothing.
      drive.clear();
      drive.push_back(std::move(next));
      while ((more = stream.next(next)) && next.sequence == drive.front().sequence) drive.push_back(std::move(next));
      res.sequences.emplace_back();
      res.sequences.back().name = drive.front().sequence;
      const uint64_t blocks_before = StoragePool::current().stats().os_allocations;
      const auto t0 = Clock::now();
      for (size_t i = 0; i < drive.size() && !sh.failed.load(); ++i, ++g) {
        const data::Frame& f = drive[i];
        const auto arrival = t0 + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double, std::milli>(static_cast<double>(i) * period_ms));
        if (!sh.follow) {
          std::this_thread::sleep_until(arrival);
          sh.weights.take();  // the newest weights, if new ones were published
        } else {
          const int64_t need = plan.weights[static_cast<size_t>(g)];
          wait_for(sh, [&] { return sh.version[sh.weights.front()] >= need || (sh.weights.take(), false); });
          if (sh.failed.load()) break;
          COMAC_CHECK(sh.version[sh.weights.front()] == need, "asynchronous run: frame ", g, " needs the weights of ",
                      need, " steps; the adapting thread published ", sh.version[sh.weights.front()]);
        }
        const int front = sh.weights.front();
        taken.weights.push_back(sh.version[front]);
        // Hand the frame over, after taking the weights: no frame is predicted by a step on itself.
        if (!sh.follow) {
          const int b = sh.frames.back();
          sh.frame_slot[b] = &f;
          sh.frame_index[b] = g;
          sh.frames.publish();
        } else if (next_step < plan.step_frames.size() && plan.step_frames[next_step] == g) {
          sh.handed[next_step] = &f;
          sh.handed_count.store(static_cast<int64_t>(++next_step), std::memory_order_release);
        }
        FrameResult fr;
        const double ms = timed_frame(*copies[front], f, fr, false);
        predicting.add("prediction (predicting thread)", ms);
        predict_ms.push_back(ms);
        latency.push_back(!sh.follow ? std::chrono::duration<double, std::milli>(Clock::now() - arrival).count()
                          : plan.latency_ms.empty() ? ms
                                                    : plan.latency_ms[static_cast<size_t>(g)]);
        if (opt.on_frame) opt.on_frame(f, fr);
        score_step(res, f, fr, one);
        res.frame_entropy.push_back(class_spread(fr).entropy);
        if (opt.progress) {
          RunProgress p;
          p.sequence = f.sequence;
          p.frame_in_sequence = static_cast<int64_t>(i) + 1;
          p.sequence_frames = static_cast<int64_t>(drive.size());
          p.frames_done = res.frames;
          p.total_frames = total;
          p.running_miou = res.sequences.back().scores.cxm.miou();
          p.ms_per_frame = ms;
          opt.progress(p);
        }
      }
      // The drive ends: the adapting thread finishes what it holds before the frames go.
      if (!sh.follow)
        wait_for(sh, [&] { return !sh.frames.fresh() && sh.idle.load(); });
      else  // taking each version as it comes: the adapting thread shows every one
        wait_for(sh, [&] { return (sh.weights.take(), sh.steps_done.load() >= static_cast<int64_t>(next_step)); });
      // What the predicting thread took from the system while the clock ran (the first drive warms up).
      if (drives++ > 0) predicting_blocks += StoragePool::current().stats().os_allocations - blocks_before;
      if (opt.progress && !sh.failed.load()) {
        RunProgress p;
        p.sequence = res.sequences.back().name;
        p.sequence_done = true;
        p.frame_in_sequence = p.sequence_frames = static_cast<int64_t>(drive.size());
        p.running_miou = res.sequences.back().scores.cxm.miou();
        opt.progress(p);
      }
    }
  } catch (...) {
    sh.stop.store(true);
    worker.join();
    throw;
  }
  sh.stop.store(true);
  worker.join();
  if (sh.error) std::rethrow_exception(sh.error);

  res.seconds = std::chrono::duration<double>(Clock::now() - run_t0).count();
  res.ms_per_frame = res.frames ? 1000.0 * res.seconds / static_cast<double>(res.frames) : 0;
  res.timer = adapter.timer();
  res.timer.merge(predicting);
  res.skipped_updates = adapter.skipped_updates();
  res.peak_rss_bytes = peak_resident_bytes();
  taken.step_frames = sh.step_frames;
  res.realtime = realtime_summary(opt.realtime_hz, res.frames, static_cast<int64_t>(sh.step_frames.size()), latency);
  res.realtime["mode"] = "async";
  res.realtime["clock"] = opt.use_cost_profile ? "profile" : opt.use_schedule ? "schedule" : "wall";
  if (opt.use_cost_profile) res.realtime["profile"] = opt.cost_profile.to_json();
  res.realtime["measured"] = FrameCosts{nearest_rank(predict_ms, 0.5), nearest_rank(sh.step_ms, 0.5)}.to_json();
  res.realtime["predicting_new_blocks_after_first_drive"] = static_cast<int64_t>(predicting_blocks);
  res.realtime["schedule"] = taken.to_json();
  return res;
}

}  // namespace comac::methods
