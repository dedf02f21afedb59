#include "comac/methods/latte/latte_method.h"

#include <cmath>

#include "autograd/ops/basic.h"
#include "autograd/ops/latte_ops.h"
#include "autograd/ops/softmax.h"
#include "autograd/tape.h"
#include "comac/methods/common/modal_forward.h"
#include "comac/methods/common/pseudo_label.h"
#include "comac/methods/common/state_io.h"
#include "kernels/elementwise.h"
#include "kernels/latte/entropy_fusion.h"
#include "kernels/latte/voxel_average.h"
#include "sparse_conv/coords.h"

namespace comac::methods {

const settings::Schema<LatteSettings>& LatteSettings::schema() {
  using namespace settings;
  static const Schema<LatteSettings> s =
      norm_affine_adam(Schema<LatteSettings>("latte"), COMAC_FIELD(lr))
          .number<double>("ema", COMAC_FIELD(ema), between(0, 1), "teacher's EMA momentum")
          .integer("window", COMAC_FIELD(window), at_least(1), "frames in the sliding window, the current one included")
          .number<double>("voxel", COMAC_FIELD(voxel), positive(), "ST voxel size (m)")
          .number<double>("range", COMAC_FIELD(range), positive(), "points within this distance (m) make ST voxels")
          .number<double>("percentile", COMAC_FIELD(percentile), between(0, 1),
                          "per-class quantile of ST entropy above which a voxel is unreliable")
          .number<double>("consistency", COMAC_FIELD(consistency), at_least(0),
                          "weight of each cross-modal ST-voxel consistency loss")
          .number<double>("median_cap", COMAC_FIELD(median_cap), positive(),
                          "pseudo-label filter: per-class threshold = min(class median confidence, cap)");
  return s;
}

LatteMethod::LatteMethod(const models::SourceModel& source, const LatteSettings& settings, std::string name)
    : MethodWith(settings, std::move(name)), ts_(source, ag::ParamGroup::NormAffine, settings.lr),
      window_(settings.window) {
  // Voxel coordinates reach range / voxel (+1 for the floor): they must pack into a site key.
  COMAC_CHECK(settings.range / settings.voxel + 1 < sparse::kCoordMax, "adapt.", name_, ": range ", settings.range,
              " m over voxels of ", settings.voxel, " m gives coordinates beyond the sparse key's ", sparse::kCoordMax);
}

FrameResult LatteMethod::predict(const data::Frame& f) { return predict_frame(ts_.teacher, f); }

namespace {

// The current points of the voxels kept for one direction of the consistency (CSR over the
// kept voxels, renumbered 0..), with their targets and weights.
struct Consistency {
  IntTensor start, points;
  Tensor q, w;
};

// Student modality `a` against the window's modality `b`: the voxels of the current frame
// whose modality-b ST voxel is reliable; target the b voxel mean, weight
// exp(-H_b) / (exp(-H_b) + exp(-H_a)).
Consistency consistency_targets(const StVoxels& st, int a, int b, int64_t n, int64_t K) {
  std::vector<int32_t> renumber(static_cast<size_t>(st.voxels), -1);
  IntTensor kept_voxel = IntTensor::empty({n});
  std::vector<int32_t> voxels;
  for (int64_t i = 0; i < n; ++i) {
    const int32_t v = st.current_voxel[i];
    if (v < 0 || !st.reliable[b][v]) {
      kept_voxel[i] = -1;
      continue;
    }
    if (renumber[v] < 0) renumber[v] = static_cast<int32_t>(voxels.size()), voxels.push_back(v);
    kept_voxel[i] = renumber[v];
  }
  const int64_t V = static_cast<int64_t>(voxels.size());
  Consistency c{IntTensor::empty({V + 1}), IntTensor(), Tensor::empty({V, K}), Tensor::empty({V})};
  int64_t rows = 0;
  for (int64_t i = 0; i < n; ++i) rows += kept_voxel[i] >= 0;
  c.points = IntTensor::empty({rows});
  kernels::voxel_point_lists(c.start.data(), c.points.data(), kept_voxel.data(), n, V);
  for (int64_t j = 0; j < V; ++j) {
    const int32_t v = voxels[j];
    for (int64_t k = 0; k < K; ++k) c.q[j * K + k] = st.prob[b][v * K + k];
    const double eb = std::exp(-static_cast<double>(st.entropy[b][v])), ea = std::exp(-static_cast<double>(st.entropy[a][v]));
    c.w[j] = static_cast<float>(eb / (eb + ea));
  }
  return c;
}

}  // namespace

void LatteMethod::cross_modal_losses(ag::Var loss[2], FrameResult& r, const data::Frame& f,
                                     const ModalOutputs& student) {
  const int64_t n = f.num_points(), K = r.prob3d.size(1);
  const Tensor teacher[2] = {r.prob2d, r.prob3d};
  build_st_voxels(st_, table_, f, teacher, window_, {.voxel = s_.voxel, .range = s_.range, .percentile = s_.percentile},
                  timer_);
  {
    StageTimer::Scope sc(timer_, "pseudo-labels");
    Tensor e[2], fused = Tensor::empty({n, K});
    for (int m = 0; m < 2; ++m) {
      e[m] = Tensor::empty({n});
      kernels::st_point_entropy(e[m].data(), st_.point_entropy[m].data(), st_.current_voxel.data(),
                                st_.entropy[m].data(), st_.reliable[m].data(), n);
    }
    kernels::entropy_fusion(fused.data(), r.prob2d.data(), e[k2D].data(), r.prob3d.data(), e[k3D].data(), n, K);
    r.pseudo_label = median_filtered_labels(fused, s_.median_cap);
  }
  for (int a = 0; a < 2; ++a) {
    loss[a] = ag::cross_entropy(student.logits(a), r.pseudo_label);
    if (s_.consistency == 0) continue;
    StageTimer::Scope sc(timer_, "consistency");
    const Consistency c = consistency_targets(st_, a, 1 - a, n, K);
    ag::Var xm = ag::voxel_consistency(ag::softmax(student.logits(a)), c.start, c.points, c.q, c.w);
    loss[a] = ag::add_scaled(loss[a], xm, static_cast<float>(s_.consistency));
  }
}

FrameResult LatteMethod::step(const data::Frame& f) {
  const int64_t K = ts_.teacher.preset.net2d.classes;
  if (f.num_points() == 0) return empty_result(K);
  COMAC_CHECK(f.has_pose, "latte: frame ", f.index, " of sequence '", f.sequence,
              "' has no ego pose (Latte moves its window with them; a SemanticKITTI folder needs its poses.txt)");
  frames_++;
  FrameResult r;
  ModalOutputs teacher;
  {
    ag::NoGradGuard ng;
    teacher = forward_modalities(ts_.teacher, f, timer_, "teacher forward");
  }
  set_probabilities(r, teacher);
  for (const Tensor* p : {&r.prob2d, &r.prob3d})  // the ST entropies and their percentiles need numbers
    if (p->defined() && kernels::count_nonfinite(p->data(), p->numel()) > 0)
      throw Error(str(name_, " teacher ", p == &r.prob2d ? "2D" : "3D", " prediction is not finite at frame ", f.index,
                      " of sequence '", f.sequence, "'; no weight was updated"));
  ModalOutputs student = forward_modalities(ts_.student.model, f, timer_, "student forward", &ts_.teacher);
  window_.begin(f);
  ag::Var loss[2];
  if (student.present[k2D]) {
    cross_modal_losses(loss, r, f, student);
  } else {  // no camera: nothing to fuse or to hold consistent; the 3D teacher's labels alone
    StageTimer::Scope sc(timer_, "pseudo-labels");
    r.pseudo_label = median_filtered_labels(r.prob3d, s_.median_cap);
    loss[k3D] = ag::cross_entropy(student.logits(k3D), r.pseudo_label);
  }
  ts_.student.opt.update(loss, r, {name(), f}, timer_);
  ts_.ema_then_restore(static_cast<float>(s_.ema), timer_);
  window_.push(f, r.prob2d, r.prob3d);
  return r;
}

void LatteMethod::save_state(ag::Checkpoint& ck) const {
  ts_.save(ck);
  window_.save(ck, name_ + ".window");
  put_counters(ck, name_ + ".counters", {frames_, skipped_});
}

void LatteMethod::load_state(const ag::Checkpoint& ck) {
  ts_.load(ck);
  window_.load(ck, name_ + ".window");
  auto c = load_counters(ck, name_ + ".counters", 2);
  frames_ = c[0];
  skipped_ = c[1];
}

}  // namespace comac::methods
