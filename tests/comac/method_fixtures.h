// Tiny source models and synthetic frames for method tests (no simulator, no pre-training).
#pragma once
#include <string>

#include "comac/data/frame.h"
#include "comac/data/stream.h"
#include "comac/methods/comac/comac_settings.h"
#include "comac/methods/method.h"
#include "comac/models/source_model.h"
#include "autograd/tape.h"
#include "comac/train/source_stats.h"
#include "tensor/random.h"

namespace comac::test {

// One small simulated sequence of n frames (a 120 x 75 camera, a 64-beam LiDAR).
inline data::Stream tiny_stream(int64_t n, const std::string& conditions = "day", int seed = 3) {
  data::StreamConfig cfg = data::parse_stream_config(
      "stream tiny\nclasses s2s\nimage 120x75\nsequence " + conditions + " seed=" + std::to_string(seed) +
          " conditions=" + conditions + " lidar=synthia64 camera=wide frames=" + std::to_string(n) + "\n",
      "tiny stream");
  return data::Stream(cfg);
}

// A method that predicts every class alike and adapts nothing: a base for test methods that
// only count or label (step defaults to predict).
class UniformMethod : public methods::Method {
 public:
  std::string name() const override { return "uniform"; }
  methods::FrameResult step(const data::Frame& f) override { return predict(f); }
  methods::FrameResult predict(const data::Frame& f) override {
    methods::FrameResult r;
    r.prob3d = Tensor::full({f.num_points(), 11}, 1.0f / 11);
    return r;
  }
  void save_state(ag::Checkpoint&) const override {}
  void load_state(const ag::Checkpoint&) override {}
  json::Value settings() const override { return json::Value::object(); }
};

inline models::Preset tiny_preset() {
  json::Value doc = json::parse(R"({
    "name": "tiny", "classes": "s2s",
    "net2d": {"widths": [4, 8, 8, 8], "blocks": [1, 1, 1, 1], "dropout": 0.0},
    "net3d": {"m": 4, "levels": 3, "scale": 4},
    "pretrain": {"iterations": 1}
  })");
  return models::parse_preset(doc, "tiny preset");
}

// A frame of random image, points in a 20 m box ahead, random pixels and labels, at the
// world's origin (identity ego pose).
inline data::Frame random_frame(Rng& rng, int64_t n = 300, int64_t h = 24, int64_t w = 40, bool image = true) {
  data::Frame f;
  f.height = h;
  f.width = w;
  f.sequence = "seq";
  f.has_pose = true;
  if (image) {
    f.image = Tensor::empty({3, h, w});
    for (int64_t i = 0; i < f.image.numel(); ++i) f.image[i] = rng.uniform();
  }
  f.points = Tensor::empty({n, 4});
  f.pixels = IntTensor::empty({n, 2});
  f.labels = IntTensor::empty({n});
  for (int64_t i = 0; i < n; ++i) {
    f.points[i * 4] = rng.uniform(2, 20);
    f.points[i * 4 + 1] = rng.uniform(-8, 8);
    f.points[i * 4 + 2] = rng.uniform(-2, 3);
    f.points[i * 4 + 3] = rng.uniform();
    f.pixels[2 * i] = static_cast<int32_t>(rng.below(h));
    f.pixels[2 * i + 1] = static_cast<int32_t>(rng.below(w));
    f.labels[i] = static_cast<int32_t>(rng.below(11));
  }
  return f;
}

// A tiny source model with statistics computed from its own features on random frames.
inline models::SourceModel tiny_source(uint64_t seed = 1) {
  models::SourceModel m = models::SourceModel::create(tiny_preset(), seed);
  Rng rng(seed + 100);
  train::ClassStatsAccumulator a2(11, m.net2d->feature_dim()), a3(11, m.net3d->feature_dim());
  m.net2d->set_norm_mode(ag::NormMode::BatchStats);
  m.net3d->set_norm_mode(ag::NormMode::BatchStats);
  for (int i = 0; i < 3; ++i) {
    data::Frame f = random_frame(rng);
    a2.add(m.net2d->forward(f.image, f.pixels).features.value(), f.labels);
    a3.add(m.net3d->forward(f.points).features.value(), f.labels);
  }
  m.stats2d = a2.finish();
  m.stats3d = a3.finish();
  return m;
}

// CoMAC on tiny nets: small queues and views, every point a pseudo-label candidate (random
// nets are never confident, so each class takes its top points).
inline methods::ComacSettings small_comac_settings(double lr = 1e-3) {
  methods::ComacSettings s;
  s.n_q = 32;
  s.n_enq = 8;
  s.tau_cf = 0.0;
  s.lr = lr;
  s.resize = {0.5, 0.75};
  s.rotate = {90, 180};
  return s;
}

// One adaptation step, the tape then cleared as the runner does between frames.
inline methods::FrameResult step_once(methods::Method& m, const data::Frame& f) {
  methods::FrameResult r = m.step(f);
  ag::tape().reset();
  return r;
}

}  // namespace comac::test
