#include "comac/methods/lame/lame_method.h"

#include "autograd/tape.h"
#include "comac/eval/segment_eval.h"
#include "comac/methods/common/adapted_model.h"
#include "comac/methods/common/modal_forward.h"
#include "kernels/normalize.h"

namespace comac::methods {

LameSettings LameSettings::from_json(const json::Value& v, const std::string& where) {
  LameSettings s;
  if (v.is_null()) return s;
  json::ConfigReader r(v, where);
  s.affinity = r.string("affinity", s.affinity);
  s.k = r.integer("k", s.k);
  s.knn_cell = r.number("knn_cell", s.knn_cell);
  s.symmetric = r.boolean("symmetric", s.symmetric);
  s.lambda = r.number("lambda", s.lambda);
  s.max_steps = r.integer("max_steps", s.max_steps);
  s.norm = r.string("norm", s.norm);
  s.lr = r.number("lr", s.lr);
  r.finish();
  COMAC_CHECK(s.affinity == "linear" || s.affinity == "knn", where, ": affinity '", s.affinity,
              "', expected linear or knn");
  COMAC_CHECK(s.k >= 1 && s.k <= 64, where, ": k ", s.k, " outside [1, 64]");
  COMAC_CHECK(s.knn_cell > 0, where, ": knn_cell ", s.knn_cell, " must be positive");
  COMAC_CHECK(s.max_steps >= 1, where, ": max_steps ", s.max_steps, " must be >= 1");
  COMAC_CHECK(s.norm == "eval" || s.norm == "batch", where, ": norm '", s.norm, "', expected eval or batch");
  return s;
}

json::Value LameSettings::to_json() const {
  json::Value v = json::Value::object();
  v["affinity"] = affinity;
  v["k"] = k;
  v["knn_cell"] = knn_cell;
  v["symmetric"] = symmetric;
  v["lambda"] = lambda;
  v["max_steps"] = max_steps;
  v["norm"] = norm;
  v["lr"] = lr;
  return v;
}

LameMethod::LameMethod(const models::SourceModel& source, const LameSettings& settings)
    : s_(settings), model_(frozen_clone(source, settings.norm == "eval")) {}

FrameResult LameMethod::predict(const data::Frame& f) {
  const int64_t K = model_.preset.net2d.classes;
  if (f.num_points() == 0) return empty_result(K);
  ag::NoGradGuard ng;
  ModalOutputs o = forward_modalities(model_, f, timer_, "forward");
  if (s_.affinity == "knn") {
    StageTimer::Scope sc(timer_, "affinity");
    search_.build(graph_, f.points, s_.k, s_.knn_cell);
    knn_.reset(graph_, s_.symmetric);
  }
  FrameResult r;
  const LameOptions opt{.lambda = static_cast<float>(s_.lambda), .max_steps = static_cast<int>(s_.max_steps)};
  for (int m = 0; m < 2; ++m) {
    if (!o.present[m]) continue;
    Tensor probs = eval::softmax_rows(o.logits(m).value());
    Affinity* w = &knn_;
    if (s_.affinity == "linear") {
      StageTimer::Scope sc(timer_, "affinity");
      const Tensor& z = o.out[m].features.value();
      Tensor fn = Tensor::empty(z.shape()), norms = Tensor::empty({z.size(0)});
      kernels::l2_normalize_forward(fn.data(), norms.data(), z.data(), z.size(0), z.size(1));
      linear_.reset(fn);
      w = &linear_;
    }
    StageTimer::Scope sc(timer_, "LAME iterations");
    Tensor y;
    steps_[m] = lame_solve(y, probs, *w, opt, scratch_);
    (m == k2D ? r.prob2d : r.prob3d) = y;
  }
  return r;
}

}  // namespace comac::methods
