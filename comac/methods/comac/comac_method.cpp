#include "comac/methods/comac/comac_method.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>

#include "autograd/ops/basic.h"
#include "autograd/ops/comac_ops.h"
#include "autograd/ops/softmax.h"
#include "autograd/tape.h"
#include "comac/eval/segment_eval.h"
#include "comac/methods/common/views.h"
#include "kernels/comac/centroid_weight.h"
#include "kernels/comac/confident_select.h"
#include "kernels/comac/fusion.h"
#include "kernels/elementwise.h"
#include "kernels/normalize.h"
#include "tensor/threads.h"

namespace comac::methods {

namespace {
constexpr int k2D = 0, k3D = 1;

Tensor normalized(const Tensor& z) {
  const int64_t n = z.size(0), f = z.size(1);
  Tensor y = Tensor::empty({n, f}), norms = Tensor::empty({n});
  kernels::l2_normalize_forward(y.data(), norms.data(), z.data(), n, f);
  return y;
}

void renormalize_rows(Tensor& t) { t = normalized(t.reshape({-1, t.size(t.dim() - 1)})).reshape(t.shape()); }

// p (probabilities or logits) of a network output.
Tensor prediction(const Tensor& logits, bool use_logits) {
  return use_logits ? logits.clone() : eval::softmax_rows(logits);
}

bool all_finite(const Tensor& t) { return kernels::count_nonfinite(t.data(), t.numel()) == 0; }
}  // namespace

ComacMethod::ComacMethod(const models::SourceModel& source, const ComacSettings& settings, uint64_t seed)
    : s_(settings), student_(source.clone()), teacher_(source.clone()), rng_(seed), K_(source.preset.net2d.classes) {
  COMAC_CHECK(source.stats2d.defined() && source.stats3d.defined(),
              "comac: the source checkpoint has no source statistics (eq. 1); re-run comac pretrain");
  const ag::ParamGroup group = s_.params == "bn" ? ag::ParamGroup::NormAffine : ag::ParamGroup::All;
  for (models::SourceModel* m : {&student_, &teacher_}) {
    // BN uses the current frame's statistics in every forward (paper: batch 1, BN batch stats).
    m->net2d->set_norm_mode(ag::NormMode::BatchStats);
    m->net3d->set_norm_mode(ag::NormMode::BatchStats);
    m->net2d->set_training(false);
    m->net3d->set_training(false);
  }
  student_.net2d->set_training(s_.student_dropout);
  student_.net3d->set_trainable(group);
  student_.net2d->set_trainable(group);
  for (auto& np : teacher_.net2d->named_parameters()) np.param->set_requires_grad(false);
  for (auto& np : teacher_.net3d->named_parameters()) np.param->set_requires_grad(false);
  std::vector<ag::Parameter*> params;
  for (auto* p : student_.net2d->parameters(group)) params.push_back(p);
  for (auto* p : student_.net3d->parameters(group)) params.push_back(p);
  opt_ = std::make_unique<ag::Adam>(params, ag::AdamOptions{.lr = static_cast<float>(s_.lr)});
  fw_[k2D].views.resize(s_.resize.size());
  fw_[k3D].views.resize(s_.rotate.size());
  order2d_.push_back(-1);  // the 2D jobs: raw, then the views by decreasing size
  for (size_t v = 0; v < s_.resize.size(); ++v) order2d_.push_back(static_cast<int>(v));
  // (std::sort with the index as tie-break, not stable_sort: libstdc++ 12's temporary buffer
  // trips AddressSanitizer's new/free check)
  std::sort(order2d_.begin() + 1, order2d_.end(),
            [&](int a, int b) { return s_.resize[a] != s_.resize[b] ? s_.resize[a] > s_.resize[b] : a < b; });
  job_error_.resize(order2d_.size() + 1);

  // Pseudo-source banks (eq. 2): N_q draws per class from N(mu_src, sigma_src), which also
  // initialise the queues (Q_0 = Z_src); the first centroids are their means.
  const models::ClassStats* stats[2] = {&source.stats2d, &source.stats3d};
  Rng bank_rng(seed ^ 0xba4c5eedull);
  for (int m = 0; m < 2; ++m) {
    Modality& md = mod_[m];
    md.F = stats[m]->mean.size(1);
    md.bank = Tensor::empty({K_, s_.n_q, md.F});
    for (int64_t k = 0; k < K_; ++k)
      for (int64_t i = 0; i < s_.n_q; ++i)
        for (int64_t j = 0; j < md.F; ++j)
          md.bank[(k * s_.n_q + i) * md.F + j] =
              bank_rng.normal(stats[m]->mean[k * md.F + j], stats[m]->stddev[k * md.F + j]);
    if (s_.renorm_source_samples) renormalize_rows(md.bank);
    md.queues = kernels::ClassQueues(K_, s_.n_q, md.F);
    md.queues.init_from(md.bank);
    md.centroids = Tensor::empty({K_, md.F});
    md.queues.centroids(md.centroids.data());
    if (s_.renorm_centroids) renormalize_rows(md.centroids);
  }
}

FrameResult ComacMethod::empty_result(const data::Frame& f) const {
  FrameResult r;
  r.prob2d = Tensor::empty({0, K_});
  r.prob3d = Tensor::empty({0, K_});
  r.pseudo_label = IntTensor::empty({0});
  return r;
}

// eq. 5-7 and the weight of eq. 8, for one modality. z: raw features (normalised here),
// z_aug: the mean of the views' normalised features.
void ComacMethod::impa(int m, TeacherOut& t, const Tensor& z, const Tensor& z_aug) {
  const Modality& md = mod_[m];
  const int64_t n = t.p.size(0);
  IntTensor k = eval::argmax_rows(t.p), k_aug = eval::argmax_rows(t.p_aug);
  Tensor zn = normalized(z), za = z_aug;
  if (s_.renorm_aug_feature) za = normalized(z_aug);
  Tensor w = Tensor::empty({n}), wa = Tensor::empty({n});
  kernels::centroid_weight_forward(w.data(), zn.data(), md.centroids.data(), k.data(), n, md.F, K_);
  kernels::centroid_weight_forward(wa.data(), za.data(), md.centroids.data(), k_aug.data(), n, md.F, K_);
  t.p_hat = Tensor::empty({n, K_});
  t.w_hat = Tensor::empty({n});
  const kernels::ImpaMode mode = s_.raw_only  ? kernels::ImpaMode::RawOnly
                                 : s_.aug_only ? kernels::ImpaMode::AugOnly
                                 : s_.no_impa  ? kernels::ImpaMode::PlainAverage
                                               : kernels::ImpaMode::Weighted;
  kernels::impa_fuse(t.p_hat.data(), t.w_hat.data(), t.p.data(), t.p_aug.data(), w.data(), wa.data(), k.data(),
                     k_aug.data(), n, K_, mode);
}

models::NetOutput ComacMethod::teacher_forward(int m, int v, const data::Frame& f) {
  ag::NoGradGuard ng;  // per thread: the jobs run on the team's threads
  if (m == k2D) {
    if (v < 0) return teacher_.net2d->forward(f.image, f.pixels);
    ImageView iv = resized_view(f.image, f.pixels, s_.resize[v]);
    return teacher_.net2d->forward(iv.image, iv.pixels);
  }
  return teacher_.net3d->forward(v < 0 ? f.points : rotated_points(f.points, s_.rotate[v]));
}

void ComacMethod::teacher_job(int j, const data::Frame& f, StageTimer& timer) {
  if (j == 0) {
    {
      StageTimer::Scope sc(timer, "teacher 3D raw");
      fw_[k3D].raw = teacher_forward(k3D, -1, f);
    }
    StageTimer::Scope sc(timer, "teacher 3D views");
    for (size_t v = 0; v < s_.rotate.size(); ++v) fw_[k3D].views[v] = teacher_forward(k3D, static_cast<int>(v), f);
    return;
  }
  const int v = order2d_[j - 1];
  StageTimer::Scope sc(timer, v < 0 ? "teacher 2D raw" : "teacher 2D views");
  (v < 0 ? fw_[k2D].raw : fw_[k2D].views[v]) = teacher_forward(k2D, v, f);
}

ComacMethod::TeacherOut ComacMethod::teacher_out(int m, const data::Frame& f) {
  TeacherOut t;
  if (m == k2D && !f.image.defined()) return t;  // no camera: the 2D modality is absent
  const Forwards& fw = fw_[m];
  const int64_t n = f.num_points(), F = fw.raw.features.size(1);
  t.present = true;
  t.prob = eval::softmax_rows(fw.raw.logits.value());
  t.p = s_.use_logits ? fw.raw.logits.value().clone() : t.prob;
  // eq. 4 and the mean of the views' normalised features, summed in view order.
  Tensor p_sum = Tensor::zeros({n, K_}), z_sum = Tensor::zeros({n, F});
  for (const models::NetOutput& o : fw.views) {
    kernels::axpy(p_sum.data(), 1.0f, prediction(o.logits.value(), s_.use_logits).data(), p_sum.numel());
    kernels::axpy(z_sum.data(), 1.0f, normalized(o.features.value()).data(), z_sum.numel());
  }
  if (fw.views.empty()) {  // no views configured: the raw prediction stands in for the average
    t.p_aug = t.p;
    z_sum = normalized(fw.raw.features.value());
  } else {
    const float inv = 1.0f / static_cast<float>(fw.views.size());
    kernels::scale_forward(p_sum.data(), p_sum.data(), inv, p_sum.numel());
    kernels::scale_forward(z_sum.data(), z_sum.data(), inv, z_sum.numel());
    t.p_aug = p_sum;
  }
  impa(m, t, fw.raw.features.value(), z_sum);
  fw_[m].raw = models::NetOutput();  // released before the student's step
  for (models::NetOutput& o : fw_[m].views) o = models::NetOutput();
  return t;
}

void ComacMethod::update_queues(int m, const Tensor& anchors, const IntTensor& cls, const IntTensor& counts,
                                bool restore) {
  Modality& md = mod_[m];
  if (restore) {
    // eq. 13, restoring branch: N_enq pseudo-source features per class; no target enqueued.
    for (int64_t k = 0; k < K_; ++k) md.queues.restore(k, md.bank.select(k), s_.n_enq, rng_);
    restores_++;
  } else {
    // eq. 12: the confident target features of each class, most confident first.
    int64_t row = 0;
    for (int64_t k = 0; k < K_; ++k) {
      md.queues.enqueue(k, anchors.data() + row * md.F, counts[k]);
      row += counts[k];
    }
    enqueues_++;
  }
  (void)cls;
  md.queues.centroids(md.centroids.data());
  if (s_.renorm_centroids) renormalize_rows(md.centroids);
}

FrameResult ComacMethod::predict(const data::Frame& f) {
  if (f.num_points() == 0) return empty_result(f);
  ag::NoGradGuard ng;
  FrameResult r;
  if (f.image.defined()) r.prob2d = eval::softmax_rows(teacher_.net2d->forward(f.image, f.pixels).logits.value());
  r.prob3d = eval::softmax_rows(teacher_.net3d->forward(f.points).logits.value());
  return r;
}

// The teacher forwards of a frame (3D raw and rotations; 2D raw and each resized view) are
// independent: read-only networks (BN with batch statistics, no dropout), a thread-local tape
// and arenas, a locked storage pool. With two or more threads they run as jobs over the team,
// one thread each, their kernels serial inside (nested regions are inactive), instead of in
// turn over the whole team, whose small kernels (the 3D side's, the small views') spend much
// of their time forking and joining. Measured (BM_ComacFrame, 2 threads, one run): embedded
// preset 112.7 ms per frame in turn, 99.5 as jobs; paper preset 2646 vs 2588 ms, little
// there: two big 2D forwards side by side contend for the shared caches and memory, so each
// takes about twice the team's time. Job 0 is the whole 3D side (a Net3D call
// keeps per-call state: its kernel-map cache), started first as the longest chain; then the 2D
// raw forward and the views by decreasing size (longest first). With "auto" the first frames
// try both ways (a warm-up each, then one timed each) and the faster is kept. Either way the
// bits are the same: no kernel's result depends on its thread count, and the views are summed
// in their order afterwards.
void ComacMethod::teachers(const data::Frame& f, TeacherOut* t) {
  const int jobs = 1 + (f.image.defined() ? 1 + static_cast<int>(s_.resize.size()) : 0);
  const int threads = std::min({num_threads(), jobs, kMaxTeacherThreads});
  bool pooled = threads >= 2 && s_.teachers == "on";
  const bool trial = threads >= 2 && s_.teachers == "auto" && trial_frames_ < 4;
  if (threads >= 2 && s_.teachers == "auto") pooled = trial ? (trial_frames_ % 2 == 1) : pooled_;
  const auto t0 = std::chrono::steady_clock::now();
  if (!pooled) {
    for (int j = 0; j < jobs; ++j) teacher_job(j, f, timer_);
  } else {
#pragma omp parallel num_threads(threads)
    {
      StageTimer& timer = side_timer_[omp_get_thread_num()];
#pragma omp for schedule(dynamic, 1)
      for (int j = 0; j < jobs; ++j) {
        try {
          teacher_job(j, f, timer);
        } catch (...) {
          job_error_[j] = std::current_exception();  // an exception must not leave the parallel region
        }
      }
    }
    for (int i = 0; i < threads; ++i) {
      timer_.merge(side_timer_[i]);  // the jobs overlap in wall-clock time
      side_timer_[i].clear();
    }
    for (int j = 0; j < jobs; ++j)
      if (job_error_[j]) {
        std::exception_ptr e = job_error_[j];
        for (auto& je : job_error_) je = nullptr;
        std::rethrow_exception(e);
      }
  }
  if (trial) {
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (trial_frames_ >= 2) trial_ms_[trial_frames_ % 2] = ms;  // frames 0, 1 warm up
    if (++trial_frames_ == 4) pooled_ = trial_ms_[1] < trial_ms_[0];
  }
  StageTimer::Scope sc(timer_, "iMPA + xMPF");
  for (int m = 0; m < 2; ++m) t[m] = teacher_out(m, f);
}

FrameResult ComacMethod::step(const data::Frame& f) {
  frames_++;
  if (f.num_points() == 0) return empty_result(f);  // nothing in view: nothing to predict or learn
  const double maps_before = map_build_ms();
  const int64_t n = f.num_points();
  FrameResult r;
  // Steps 1-3: teacher raw + views, iMPA, per modality.
  TeacherOut t[2];
  teachers(f, t);
  // Step 4: xMPF (eq. 8-10). A missing modality has weight zero.
  Tensor pxm = Tensor::empty({n, K_});
  {
    StageTimer::Scope sc(timer_, "iMPA + xMPF");
    kernels::xmpf_fuse(pxm.data(), t[0].present ? t[0].p_hat.data() : nullptr,
                       t[0].present ? t[0].w_hat.data() : nullptr, t[1].p_hat.data(), t[1].w_hat.data(), n, K_,
                       s_.no_xmpf);
  }
  IntTensor y = eval::argmax_rows(pxm);
  r.pseudo_label = y;
  // The scored prediction, made before the update.
  if (s_.predict == "teacher") {
    if (t[0].present) r.prob2d = t[0].prob;
    r.prob3d = t[1].prob;
  } else if (s_.predict == "impa") {
    if (t[0].present) r.prob2d = s_.use_logits ? eval::softmax_rows(t[0].p_hat) : t[0].p_hat;
    r.prob3d = s_.use_logits ? eval::softmax_rows(t[1].p_hat) : t[1].p_hat;
  } else if (s_.predict == "xmpf") {
    Tensor q = s_.use_logits ? eval::softmax_rows(pxm) : pxm;
    if (t[0].present) r.prob2d = q;
    r.prob3d = q;
  }

  // Step 5: student on the raw input; CMQ update; losses.
  models::NetOutput so[2];
  {
    StageTimer::Scope sc(timer_, "student forward");
    if (t[0].present) so[0] = student_.net2d->forward(f.image, f.pixels);
    so[1] = student_.net3d->forward(f.points);
  }
  if (s_.predict == "student") {
    if (t[0].present) r.prob2d = eval::softmax_rows(so[0].logits.value());
    r.prob3d = eval::softmax_rows(so[1].logits.value());
  }
  // One restoring flag gamma_t per step (1.11.8); per class is an option (then drawn below).
  const bool restore_step = !s_.no_restore && rng_.uniform() <= s_.p_rs;
  ag::Var loss;
  for (int m = 0; m < 2; ++m) {
    if (!t[m].present) continue;
    ag::Var ce = ag::cross_entropy(so[m].logits, y);
    // eq. 11: per class, the confident points of the student's raw prediction.
    Tensor probs;
    IntTensor idx = IntTensor::empty({K_, s_.n_enq}), counts = IntTensor::empty({K_});
    ag::Var anchors;
    IntTensor cls;
    {
      StageTimer::Scope sc(timer_, "queues");
      probs = eval::softmax_rows(so[m].logits.value());
      kernels::confident_select(idx.data(), counts.data(), probs.data(), n, K_,
                                {.tau = static_cast<float>(s_.tau_cf), .n_enq = s_.n_enq,
                                 .require_argmax = s_.require_argmax});
      int64_t total = 0;
      for (int64_t k = 0; k < K_; ++k) total += counts[k];
      IntTensor flat = IntTensor::empty({total});
      cls = IntTensor::empty({total});
      int64_t row = 0;
      for (int64_t k = 0; k < K_; ++k)
        for (int32_t j = 0; j < counts[k]; ++j) {
          flat[row] = idx[k * s_.n_enq + j];
          cls[row++] = static_cast<int32_t>(k);
        }
      anchors = ag::gather_rows(ag::l2_normalize(so[m].features), flat);
      if (!s_.no_update) {
        bool restore = restore_step;
        if (s_.gamma_per_class) restore = !s_.no_restore && rng_.uniform() <= s_.p_rs;
        update_queues(m, anchors.value(), cls, counts, restore);
      }
    }
    ag::Var lm = ce;
    if (s_.lambda_cts != 0.0 && anchors.size(0) > 0) {
      StageTimer::Scope sc(timer_, "contrastive");
      ag::Var cts = ag::class_contrastive(anchors, cls, mod_[m].queues.features(), K_, s_.contrastive);
      lm = ag::add_scaled(ce, cts, static_cast<float>(s_.lambda_cts));
    }
    loss = loss.defined() ? ag::add(loss, lm) : lm;
  }
  // Step 6: one optimiser step on both students, teacher EMA.
  r.loss = loss.value()[0];
  if (!std::isfinite(r.loss)) {
    ag::tape().reset();
    r.skipped = true;
    skipped_++;
  } else {
    {
      StageTimer::Scope sc(timer_, "backward");
      opt_->zero_grad();
      if (loss.requires_grad()) ag::tape().backward(loss);
    }
    StageTimer::Scope sc(timer_, "optimizer");
    if (s_.clip_grad_norm > 0) opt_->clip_grad_norm(s_.clip_grad_norm);
    if (opt_->step()) {
      r.updated = true;
    } else {
      r.skipped = true;
      skipped_++;
    }
  }
  {
    StageTimer::Scope sc(timer_, "EMA");
    ag::ema_update(*teacher_.net2d, *student_.net2d, static_cast<float>(s_.lambda_s));
    ag::ema_update(*teacher_.net3d, *student_.net3d, static_cast<float>(s_.lambda_s));
  }
  (void)all_finite;
  // Part of the 3D stages above, shown apart: the 3D kernel maps of the raw cloud, each rotated
  // view and the student's forward.
  timer_.add("3D kernel maps (within the 3D stages)", map_build_ms() - maps_before);
  return r;
}

double ComacMethod::map_build_ms() {
  return teacher_.net3d->maps().build_ms() + student_.net3d->maps().build_ms();
}

void ComacMethod::save_state(ag::Checkpoint& ck) const {
  ck.put_module("student.net2d", *student_.net2d);
  ck.put_module("student.net3d", *student_.net3d);
  ck.put_module("teacher.net2d", *teacher_.net2d);
  ck.put_module("teacher.net3d", *teacher_.net3d);
  ck.put_optimizer("adam", *opt_);
  for (int m = 0; m < 2; ++m) {
    const std::string p = m == 0 ? "cmq2d" : "cmq3d";
    ck.put(p + ".features", mod_[m].queues.features());
    ck.put_long(p + ".heads", mod_[m].queues.heads());
    ck.put_long(p + ".sums", mod_[m].queues.sums_bits());
    ck.put(p + ".centroids", mod_[m].centroids);
    ck.put(p + ".bank", mod_[m].bank);
  }
  LongTensor st = LongTensor::empty({7});
  auto rs = rng_.state();
  for (int j = 0; j < 4; ++j) st[j] = static_cast<int64_t>(rs[j]);
  st[4] = frames_;
  st[5] = restores_;
  st[6] = enqueues_;
  ck.put_long("comac.counters", st);
  LongTensor sk = LongTensor::full({1}, skipped_);
  ck.put_long("comac.skipped", sk);
}

void ComacMethod::load_state(const ag::Checkpoint& ck) {
  ck.load_module("student.net2d", *student_.net2d);
  ck.load_module("student.net3d", *student_.net3d);
  ck.load_module("teacher.net2d", *teacher_.net2d);
  ck.load_module("teacher.net3d", *teacher_.net3d);
  ck.load_optimizer("adam", *opt_);
  for (int m = 0; m < 2; ++m) {
    const std::string p = m == 0 ? "cmq2d" : "cmq3d";
    mod_[m].queues.load(ck.get(p + ".features"), ck.get_long(p + ".heads"), ck.get_long(p + ".sums"));
    mod_[m].centroids.copy_from(ck.get(p + ".centroids", mod_[m].centroids.shape()));
    mod_[m].bank.copy_from(ck.get(p + ".bank", mod_[m].bank.shape()));
  }
  const LongTensor& st = ck.get_long("comac.counters");
  rng_.set_state({(uint64_t)st[0], (uint64_t)st[1], (uint64_t)st[2], (uint64_t)st[3]});
  frames_ = st[4];
  restores_ = st[5];
  enqueues_ = st[6];
  skipped_ = ck.get_long("comac.skipped")[0];
}

}  // namespace comac::methods
