// One interface for every adaptation method (CoMAC and the baselines): given a frame, return
// the prediction made BEFORE adapting on it (the one-pass I-Test protocol), then adapt.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "autograd/checkpoint.h"
#include "comac/data/frame.h"
#include "comac/methods/common/job_scheduler.h"
#include "comac/models/source_model.h"
#include "comac/util/json.h"
#include "comac/util/stage_timer.h"

namespace comac::methods {

struct FrameResult {
  Tensor prob2d, prob3d;   // [N, C] softmax of each modality: the scored prediction (either may be undefined)
  IntTensor pseudo_label;  // [N] the method's pseudo-label (-100 where it keeps none), when it makes one
  bool updated = false;    // an optimizer step was applied (a non-finite loss or gradient is an error)
  double loss = 0.0;       // the adaptation loss (0 when none)
  // Diagnostics, when asked (Method::set_diagnostics), for analysis only: per-point labels of
  // the method's intermediate predictions (-100: none at that point), scored against the
  // ground truth by the runner, and named values (queue ages ...), recorded per frame.
  std::vector<std::pair<std::string, IntTensor>> analysis_labels;
  std::vector<std::pair<std::string, double>> analysis_values;
};

// What a method's predict() reads that adaptation changes, held once so that a publication
// of new weights walks two lists (Method::prediction_state).
struct PredictionState {
  std::vector<models::SourceModel*> models;
  std::vector<Tensor*> tensors;
};

class Method {
 public:
  virtual ~Method() = default;
  virtual std::string name() const = 0;
  // Predicts the frame with the current weights, then adapts on it.
  virtual FrameResult step(const data::Frame& frame) = 0;
  // Predicts with the current weights, no adaptation (E-Test re-scoring).
  virtual FrameResult predict(const data::Frame& frame) = 0;
  // Adaptation state (weights, optimizer moments, queues, generators) for resume.
  virtual void save_state(ag::Checkpoint& ck) const = 0;
  virtual void load_state(const ag::Checkpoint& ck) = 0;
  // The settings it runs with (for the results JSON).
  virtual json::Value settings() const = 0;
  // The models predict() reads that adaptation changes (every parameter and buffer of them):
  // the asynchronous mode copies them from the adapting instance into predicting ones built
  // the same way (runner/async_runner.h). None: the prediction never changes.
  virtual std::vector<models::SourceModel*> prediction_models() { return {}; }
  // What else predict() reads that adaptation changes, copied with those models (CoMAC's queue
  // centroids when it scores iMPA or xMPF, which weigh by them). Each keeps its shape.
  virtual std::vector<Tensor*> prediction_tensors() { return {}; }
  PredictionState prediction_state() { return {prediction_models(), prediction_tensors()}; }

  // How its frame's jobs share the threads (the run's RunOptions::teacher_jobs and
  // student_jobs, handed over by the runner before the first frame); a method whose frame is
  // not split into jobs ignores it. The same bits every way.
  virtual void set_frame_schedule(const FrameJobModes& modes) { (void)modes; }

  StageTimer& timer() { return timer_; }
  // Fill FrameResult's analysis fields (a method without any ignores it).
  void set_diagnostics(bool on) { diagnostics_ = on; }
  // Updates skipped: none now that a non-finite loss or gradient is a comac::Error naming the
  // stage and the frame (common/modal_optimizer.h); the count stays 0, kept so that the state
  // files and results written before load and read as they did.
  int64_t skipped_updates() const { return skipped_; }

 protected:
  StageTimer timer_;
  int64_t skipped_ = 0;
  bool diagnostics_ = false;
};

// Methods by name: source, pslabel, tent, lame, xmuda_pl, mmtta, mmtta_rs, cotta, eata, eta, comac;
// beyond the paper, latte.
// `settings` is the method's section of the preset's "adapt" object (may be null: defaults).
std::unique_ptr<Method> make_method(const std::string& name, const models::SourceModel& source,
                                    const json::Value& settings, uint64_t seed);
// A method's settings as a Markdown table (key, default, allowed values, meaning), from its
// field table; "" for a method without settings (source).
std::string method_settings_help(const std::string& name);
std::vector<std::string> method_names();
// Methods beyond the CoMAC paper, registered like the others but not in method_names() (Table 1
// and `--methods all` stay the paper's): latte.
std::vector<std::string> beyond_paper_method_names();
// Every name make_method knows, the ones of libraries not linked too (lame without comac_lame).
std::vector<std::string> known_method_names();
// Reads `settings` (as make_method takes them) against the method's schema without building
// it: an unknown method, an unknown key, a wrong type or a value out of range is a comac::Error
// naming "adapt.<name>" (run_settings.h checks a whole run's settings with it up front).
void check_method_settings(const std::string& name, const json::Value& settings);
// The adaptation tiers by cost (registry.cpp), beyond the paper: named settings presets of a
// method (bn: Source on each frame's BN statistics; comac-static: CoMAC forward only, lr 0),
// made by make_method by name like the methods. Not in method_names(): Table 1 stays the paper's.
std::vector<std::string> tier_names();
// "beyond the paper: <what it is>" for a tier or a method beyond the paper (latte), "" for the
// paper's methods and baselines: the label every list of methods shows beside them.
std::string method_note(const std::string& name);

}  // namespace comac::methods
