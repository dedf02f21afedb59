#include "comac/train/pretrain.h"

#include <sys/stat.h>

#include <chrono>
#include <cmath>
#include <filesystem>

#include "autograd/ops/basic.h"
#include "autograd/ops/softmax.h"
#include "autograd/optim/optimizer.h"
#include "autograd/tape.h"
#include "comac/data/stream.h"
#include "comac/eval/evaluate_nets.h"
#include "comac/train/augment.h"
#include "comac/train/source_stats.h"

namespace comac::train {

namespace {

data::Stream source_stream(const models::Preset& p, const std::string& split, int64_t frames) {
  data::StreamConfig cfg = data::builtin_stream("sim-kitti", split);
  const int64_t keep = split == "train" ? p.pretrain.source_sequences : p.pretrain.val_sequences;
  if (keep > 0 && keep < static_cast<int64_t>(cfg.sequences.size())) cfg.sequences.resize(static_cast<size_t>(keep));
  data::StreamOptions o;
  o.frames = frames;
  o.width = p.source_width;
  o.height = p.source_height;
  o.classes = p.classes;
  return data::Stream(cfg, o);
}

// Random sampling over a stream without holding it all: a buffer of frames; each draw takes a
// random slot and refills it with the stream's next frame (cycling at the end).
class ShuffleBuffer {
 public:
  ShuffleBuffer(data::Stream& s, size_t size, Rng& rng) : s_(s), rng_(rng) {
    buf_.resize(size);
    for (auto& f : buf_) pull(f);
  }
  const std::vector<data::Frame>& frames() const { return buf_; }
  data::Frame draw() {
    size_t i = rng_.below(buf_.size());
    data::Frame out = std::move(buf_[i]);
    pull(buf_[i]);
    return out;
  }

 private:
  void pull(data::Frame& f) {
    if (!s_.next(f)) {
      s_.rewind();
      COMAC_CHECK(s_.next(f), "pre-training: the source stream has no frames");
    }
    f.depth = Tensor();  // not used for training
    f.label_image = IntTensor();
  }
  data::Stream& s_;
  Rng& rng_;
  std::vector<data::Frame> buf_;
};

// xMUDA's class weights: log(5 N / n_c), divided by their minimum (rare classes weigh more);
// counted on the frames at hand, a class never seen gets the largest weight.
Tensor class_weights(const std::vector<data::Frame>& frames, int64_t classes) {
  std::vector<double> n(static_cast<size_t>(classes), 0.0);
  double total = 0;
  for (const data::Frame& f : frames)
    for (int64_t i = 0; i < f.labels.numel(); ++i)
      if (f.labels[i] >= 0) {
        n[f.labels[i]]++;
        total++;
      }
  Tensor w = Tensor::empty({classes});
  double lo = INFINITY, hi = 0;
  for (int64_t c = 0; c < classes; ++c)
    if (n[c] > 0) {
      w[c] = static_cast<float>(std::log(5.0 * total / n[c]));
      lo = std::min<double>(lo, w[c]);
      hi = std::max<double>(hi, w[c]);
    }
  for (int64_t c = 0; c < classes; ++c) w[c] = n[c] > 0 ? static_cast<float>(w[c] / lo) : static_cast<float>(hi / lo);
  return w;
}

double lr_at(const models::PretrainRecipe& r, int64_t it, int64_t total) {
  double lr = r.lr;
  for (double f : r.decay_at)
    if (it >= static_cast<int64_t>(std::llround(f * total))) lr *= 0.1;
  return lr;
}

std::string state_path(const std::string& dir) { return dir + "/pretrain_state.ckpt"; }

}  // namespace

eval::ModalityScores validate_source(models::SourceModel& model, int64_t frames_per_sequence) {
  data::Stream val = source_stream(model.preset, "val", frames_per_sequence);
  auto seqs = eval::evaluate_nets(model.net2d.get(), model.net3d.get(), val, ag::NormMode::Eval);
  eval::ModalityScores all;
  for (auto& s : seqs) {
    all.c2d.merge(s.scores.c2d);
    all.c3d.merge(s.scores.c3d);
    all.cxm.merge(s.scores.cxm);
  }
  json::Value v = json::Value::object();
  v["2d"] = 100.0 * all.c2d.miou();
  v["3d"] = 100.0 * all.c3d.miou();
  v["xm"] = 100.0 * all.cxm.miou();
  model.validation = v;
  return all;
}

PretrainResult pretrain(const models::Preset& preset, const PretrainOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  const models::PretrainRecipe& r = preset.pretrain;
  const int64_t total = opt.iterations > 0 ? opt.iterations : r.iterations;
  COMAC_CHECK(!opt.out_dir.empty(), "pretrain: no output folder");
  std::filesystem::create_directories(opt.out_dir);

  PretrainResult res;
  res.model = models::SourceModel::create(preset, r.seed);
  models::SourceModel& m = res.model;
  ag::Adam opt2d(m.net2d->parameters(), {.lr = static_cast<float>(r.lr)});
  ag::Adam opt3d(m.net3d->parameters(), {.lr = static_cast<float>(r.lr)});
  Rng data_rng(r.seed * 31 + 7), aug_rng(r.seed * 131 + 11);
  int64_t start = 0;
  double loss2d = 0, loss3d = 0;

  // Resume: the state of an interrupted run with the same preset.
  if (opt.resume && std::filesystem::exists(state_path(opt.out_dir))) {
    ag::Checkpoint ck = ag::Checkpoint::load(state_path(opt.out_dir));
    auto diff = models::preset_differences(json::parse(ck.meta("preset"), state_path(opt.out_dir)),
                                           models::preset_to_json(preset));
    COMAC_CHECK(diff.empty(), "pretrain: ", state_path(opt.out_dir), " belongs to another preset (", diff.front(),
                "); remove it or choose another --out");
    ck.load_module("net2d", *m.net2d);
    ck.load_module("net3d", *m.net3d);
    ck.load_optimizer("adam2d", opt2d);
    ck.load_optimizer("adam3d", opt3d);
    start = ck.get_long("iteration")[0];
    const LongTensor& rs = ck.get_long("rng");
    data_rng.set_state({(uint64_t)rs[0], (uint64_t)rs[1], (uint64_t)rs[2], (uint64_t)rs[3]});
    aug_rng.set_state({(uint64_t)rs[4], (uint64_t)rs[5], (uint64_t)rs[6], (uint64_t)rs[7]});
    loss2d = ck.get("losses")[0];
    loss3d = ck.get("losses")[1];
    res.resumed = true;
  }

  data::Stream train = source_stream(preset, "train", r.source_frames_per_sequence);
  ShuffleBuffer buffer(train, static_cast<size_t>(std::max<int64_t>(1, opt.shuffle_buffer)), data_rng);
  const Tensor weights = r.class_weights ? class_weights(buffer.frames(), preset.net2d.classes) : Tensor();
  Augment2D a2{.crop_w = r.crop_w, .crop_h = r.crop_h, .hflip = r.hflip, .jitter = r.color_jitter};
  Augment3D a3{.rotation_noise = r.rotation_noise, .flip_y = r.flip_y, .rotate_z = r.rotate_z,
               .translate = r.translate};
  m.net2d->set_norm_mode(ag::NormMode::Train);
  m.net3d->set_norm_mode(ag::NormMode::Train);
  m.net2d->set_training(true);
  m.net3d->set_training(true);
  const int64_t report_every = std::max<int64_t>(1, total / 100);
  auto t_loop = std::chrono::steady_clock::now();
  for (int64_t it = start; it < total; ++it) {
    const double lr = lr_at(r, it, total);
    opt2d.set_lr(static_cast<float>(lr));
    opt3d.set_lr(static_cast<float>(lr));
    opt2d.zero_grad();
    opt3d.zero_grad();
    double l2 = 0, l3 = 0;
    for (int64_t b = 0; b < r.batch; ++b) {
      data::Frame f = augment_frame_2d(buffer.draw(), a2, aug_rng);
      if (f.num_points() == 0) continue;
      const float inv_b = 1.0f / static_cast<float>(r.batch);
      ag::Var loss2 = ag::scale(ag::cross_entropy(m.net2d->forward(f.image, f.pixels).logits, f.labels, weights), inv_b);
      ag::tape().backward(loss2);
      Tensor pts = augment_points(f.points, a3, aug_rng);
      float offset[3] = {0, 0, 0};
      if (a3.translate)
        random_offset(offset, pts, preset.net3d.scn.voxelize.scale, preset.net3d.scn.voxelize.full_scale, aug_rng);
      ag::Var loss3 = ag::scale(ag::cross_entropy(m.net3d->forward(pts, offset).logits, f.labels, weights), inv_b);
      ag::tape().backward(loss3);
      l2 += loss2.value()[0];
      l3 += loss3.value()[0];
    }
    // A non-finite gradient skips that modality's step (counted in the loss average as is).
    opt2d.step();
    opt3d.step();
    loss2d = it == 0 ? l2 : 0.98 * loss2d + 0.02 * l2;
    loss3d = it == 0 ? l3 : 0.98 * loss3d + 0.02 * l3;
    const int64_t done = it + 1;
    if (r.checkpoint_every > 0 && (done % r.checkpoint_every == 0) && done < total) {
      ag::Checkpoint ck;
      ck.set_meta("preset", models::preset_to_json(preset).dump());
      ck.put_module("net2d", *m.net2d);
      ck.put_module("net3d", *m.net3d);
      ck.put_optimizer("adam2d", opt2d);
      ck.put_optimizer("adam3d", opt3d);
      LongTensor itv = LongTensor::full({1}, done);
      ck.put_long("iteration", itv);
      LongTensor rs = LongTensor::empty({8});
      auto s1 = data_rng.state(), s2 = aug_rng.state();
      for (int j = 0; j < 4; ++j) {
        rs[j] = static_cast<int64_t>(s1[j]);
        rs[4 + j] = static_cast<int64_t>(s2[j]);
      }
      ck.put_long("rng", rs);
      Tensor ls = Tensor::empty({2});
      ls[0] = static_cast<float>(loss2d);
      ls[1] = static_cast<float>(loss3d);
      ck.put("losses", ls);
      ck.save(state_path(opt.out_dir));
    }
    if (opt.progress && (done % report_every == 0 || done == total)) {
      PretrainProgress p;
      p.iteration = done;
      p.total = total;
      p.loss2d = loss2d;
      p.loss3d = loss3d;
      p.lr = lr;
      p.resumed = res.resumed;
      p.ms_per_iteration =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_loop).count() /
          static_cast<double>(done - start);
      opt.progress(p);
    }
  }
  res.iterations = total;
  // Source statistics over the training split without augmentation, then validation.
  {
    data::Stream stats_stream = source_stream(preset, "train", r.source_frames_per_sequence);
    compute_source_stats(m, stats_stream);
  }
  if (opt.validate) res.validation = validate_source(m, r.val_frames_per_sequence);
  m.save(opt.out_dir + "/source.ckpt");
  std::filesystem::remove(state_path(opt.out_dir));
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace comac::train
