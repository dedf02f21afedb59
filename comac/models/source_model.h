// The source model pair the adaptation starts from, with the source statistics the paper
// keeps (eq. 1-2): per class and modality the mean and standard deviation of the
// L2-normalised source features. One checkpoint holds it all: the preset it was trained with,
// both networks, the statistics, the validation scores.
#pragma once
#include <memory>
#include <string>

#include "autograd/checkpoint.h"
#include "comac/models/net2d.h"
#include "comac/models/net3d.h"
#include "comac/models/preset.h"

namespace comac::models {

// mean / std [K, F] of normalised features per class; count [K] of source points behind them.
struct ClassStats {
  Tensor mean, stddev;
  LongTensor count;
  bool defined() const { return mean.defined(); }
};

struct SourceModel {
  Preset preset;
  std::unique_ptr<Net2D> net2d;
  std::unique_ptr<Net3D> net3d;
  ClassStats stats2d, stats3d;
  json::Value validation;  // scores on the source validation split, when known

  // Fresh networks for a preset (weights from `seed`).
  static SourceModel create(const Preset& preset, uint64_t seed);
  // A copy with its own networks and the same weights and statistics (teacher / student).
  SourceModel clone() const;

  void save(const std::string& path) const;
  // Loads a checkpoint. With `expected` set, its preset must match the checkpoint's (other
  // than the adaptation settings); a difference is a comac::Error listing the keys.
  static SourceModel load(const std::string& path, const Preset* expected = nullptr);
};

}  // namespace comac::models
