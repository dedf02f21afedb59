#include "comac/models/source_model.h"

#include "tensor/error.h"

namespace comac::models {

SourceModel SourceModel::create(const Preset& preset, uint64_t seed) {
  SourceModel m;
  m.preset = preset;
  Rng rng(seed);
  m.net2d = std::make_unique<Net2D>(preset.net2d, rng);
  m.net3d = std::make_unique<Net3D>(preset.net3d, rng);
  return m;
}

SourceModel SourceModel::clone() const {
  SourceModel m = create(preset, 0);
  m.net2d->copy_state_from(*net2d);
  m.net3d->copy_state_from(*net3d);
  m.stats2d = stats2d;
  m.stats3d = stats3d;
  m.validation = validation;
  return m;
}

namespace {
void put_stats(ag::Checkpoint& ck, const std::string& p, const ClassStats& s) {
  if (!s.defined()) return;
  ck.put(p + ".mean", s.mean);
  ck.put(p + ".std", s.stddev);
  ck.put_long(p + ".count", s.count);
}
ClassStats get_stats(const ag::Checkpoint& ck, const std::string& p, int64_t K, int64_t F) {
  ClassStats s;
  if (!ck.has(p + ".mean")) return s;
  s.mean = ck.get(p + ".mean", {K, F}).clone();
  s.stddev = ck.get(p + ".std", {K, F}).clone();
  s.count = ck.get_long(p + ".count").clone();
  return s;
}
// What must agree between a checkpoint's preset and the one in use: everything but the
// adaptation settings, the pre-training schedule's bookkeeping and the cluster task size.
json::Value architecture(const json::Value& preset) {
  json::Value v = json::Value::object();
  for (auto& [k, x] : preset.items())
    if (k != "adapt" && k != "name" && k != "target_frames_per_sequence" && k != "task") v[k] = x;
  return v;
}
}  // namespace

void SourceModel::save(const std::string& path) const {
  ag::Checkpoint ck;
  ck.set_meta("preset", preset_to_json(preset).dump());
  ck.set_meta("kind", "comac source model");
  if (!validation.is_null()) ck.set_meta("validation", validation.dump());
  ck.put_module("net2d", *net2d);
  ck.put_module("net3d", *net3d);
  put_stats(ck, "stats2d", stats2d);
  put_stats(ck, "stats3d", stats3d);
  ck.save(path);
}

SourceModel SourceModel::load(const std::string& path, const Preset* expected) {
  ag::Checkpoint ck = ag::Checkpoint::load(path);
  COMAC_CHECK(ck.has_meta("kind") && ck.meta("kind") == "comac source model", "checkpoint ", path,
              " is not a comac source model (no 'kind' metadata)");
  json::Value stored = json::parse(ck.meta("preset"), path + " (preset)");
  Preset p = parse_preset(stored, path + " (preset)");
  if (expected) {
    auto diff = preset_differences(architecture(stored), architecture(preset_to_json(*expected)));
    if (!diff.empty()) {
      std::string msg = str("checkpoint ", path, " was trained with preset '", p.name, "', which differs from '",
                            expected->name, "' in:");
      for (auto& d : diff) msg += "\n  " + d;
      throw Error(msg);
    }
    p.adapt = expected->adapt;  // the adaptation settings in use win
    p.name = expected->name;
    p.target_frames_per_sequence = expected->target_frames_per_sequence;
  }
  SourceModel m = create(p, 0);
  ck.load_module("net2d", *m.net2d);
  ck.load_module("net3d", *m.net3d);
  m.stats2d = get_stats(ck, "stats2d", p.net2d.classes, m.net2d->feature_dim());
  m.stats3d = get_stats(ck, "stats3d", p.net3d.classes, m.net3d->feature_dim());
  if (ck.has_meta("validation")) m.validation = json::parse(ck.meta("validation"), path + " (validation)");
  return m;
}

}  // namespace comac::models
