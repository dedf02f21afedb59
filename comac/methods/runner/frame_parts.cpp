#include "comac/methods/runner/frame_parts.h"

#include <chrono>
#include <cmath>

#include "autograd/tape.h"
#include "comac/util/trace.h"
#include "tensor/storage.h"

namespace comac::methods {

double timed_frame(Method& method, const data::Frame& f, FrameResult& fr, bool adapt) {
  StoragePool::current().begin_frame();
  const double trace_us = trace::on() ? trace::now_us() : -1.0;
  const auto t0 = std::chrono::steady_clock::now();
  fr = adapt ? method.step(f) : method.predict(f);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (trace_us >= 0.0) trace::frame(f.sequence, f.index, trace_us, trace::now_us());
  ag::tape().reset();
  StoragePool::current().end_frame();  // measures the frame, keeps headroom (tensor/storage.h)
  return ms;
}

void score_step(RunResult& res, const data::Frame& f, const FrameResult& fr, eval::ModalityScores& one) {
  eval::SequenceScores& sc = res.sequences.back();
  eval::score_frame(sc.scores, fr.prob2d, fr.prob3d, f.labels);
  if (fr.pseudo_label.defined() && fr.pseudo_label.numel() == f.labels.numel()) {
    // Points the method left without a pseudo-label (-100: filtered out) stay out of its confusion.
    IntTensor kept = f.labels.clone();
    for (int64_t i = 0; i < kept.numel(); ++i)
      if (fr.pseudo_label[i] == data::kIgnore) kept[i] = data::kIgnore;
    sc.scores.cpl.add(fr.pseudo_label.data(), kept.data(), kept.numel());
  }
  one.c2d.clear();
  one.c3d.clear();
  one.cxm.clear();
  eval::score_frame(one, fr.prob2d, fr.prob3d, f.labels);
  res.frame_miou.push_back(one.cxm.total() ? one.cxm.miou(eval::EmptyClass::Skip) : NAN);
  res.frame_sequence.push_back(static_cast<int32_t>(res.sequences.size() - 1));
  sc.frames++;
  sc.points += f.num_points();
  res.frames++;
}

void record_diagnostics(RunResult& res, const data::Frame& f, const FrameResult& fr) {
  auto series = [&](const std::string& name) -> std::vector<double>& {
    for (auto& s : res.diagnostics)
      if (s.first == name) return s.second;
    res.diagnostics.emplace_back(name, std::vector<double>());
    return res.diagnostics.back().second;
  };
  auto put = [&](const std::string& name, double v) {
    std::vector<double>& s = series(name);
    s.resize(static_cast<size_t>(res.frames - 1), NAN);  // frames that did not report it
    s.push_back(v);
  };
  for (const auto& [name, labels] : fr.analysis_labels) {
    COMAC_CHECK(labels.numel() == f.labels.numel(), "diagnostics '", name, "': ", labels.numel(), " labels for ",
                f.labels.numel(), " points");
    int64_t n = 0, right = 0;
    for (int64_t i = 0; i < labels.numel(); ++i) {
      if (labels[i] == data::kIgnore || f.labels[i] == data::kIgnore) continue;
      n++;
      right += labels[i] == f.labels[i];
    }
    put(name, n ? static_cast<double>(right) / static_cast<double>(n) : NAN);
  }
  for (const auto& [name, v] : fr.analysis_values) put(name, v);
}

}  // namespace comac::methods
