// The frames and source model the per-frame benchmarks run on: the embedded (0) or paper (1)
// preset's networks freshly initialised (cost does not depend on the weights) with source
// statistics taken from their own features, and kFrames simulated s2s target frames at the
// preset's camera size, built once per preset and cached.
#pragma once
#include <map>
#include <vector>

#include "comac/data/stream.h"
#include "comac/data/stream_config.h"
#include "comac/models/preset.h"
#include "comac/train/source_stats.h"

namespace comac::bench {
constexpr int kFrames = 4;  // distinct frames cycled through (a new frame every step)

struct FrameSetup {
  models::SourceModel source;
  std::vector<data::Frame> frames;
};

inline FrameSetup& frame_setup(int preset_index) {
  static std::map<int, FrameSetup> cache;
  auto it = cache.find(preset_index);
  if (it != cache.end()) return it->second;
  models::Preset p = models::load_preset(preset_index == 0 ? "embedded" : "paper");
  data::StreamOptions o;
  o.width = p.target_width;
  o.height = p.target_height;
  o.frames = kFrames;
  o.classes = p.classes;
  data::Stream stream(data::builtin_stream(p.classes, "train"), o);
  FrameSetup s{models::SourceModel::create(p, 1), {}};
  for (int i = 0; i < kFrames; ++i) {
    data::Frame f;
    stream.next(f);
    s.frames.push_back(std::move(f));
  }
  const int64_t k = data::kNumClasses;
  train::ClassStatsAccumulator a2(k, s.source.net2d->feature_dim()), a3(k, s.source.net3d->feature_dim());
  s.source.net2d->set_norm_mode(ag::NormMode::BatchStats);
  s.source.net3d->set_norm_mode(ag::NormMode::BatchStats);
  for (const data::Frame& f : s.frames) {
    a2.add(s.source.net2d->forward(f.image, f.pixels).features.value(), f.labels);
    a3.add(s.source.net3d->forward(f.points).features.value(), f.labels);
  }
  s.source.stats2d = a2.finish();
  s.source.stats3d = a3.finish();
  return cache.emplace(preset_index, std::move(s)).first->second;
}

}  // namespace comac::bench
