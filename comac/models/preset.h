// Presets: every size and recipe a run depends on, in one JSON document that is dumped in
// full at the start of every run and stored in each checkpoint. Two are built in:
//   paper     the paper's networks and sizes (UNetResNet34 at 480 x 302, UNetSCN m = 16 with 7
//             levels, scale 20, full_scale 4096) and xMUDA's pre-training recipe
//   embedded  the default: small enough that pre-training takes <= 10 minutes on 2 cores and
//             an adaptation frame <= 100 ms (the reasons are in the "why" fields)
// A preset may also be a JSON file; unknown keys are errors naming the key and the file.
#pragma once
#include <string>
#include <vector>

#include "comac/models/net2d.h"
#include "comac/models/net3d.h"
#include "comac/util/json.h"
#include "comac/util/settings_schema.h"

namespace comac::models {

struct PretrainRecipe {
  int64_t iterations = 100000;
  int64_t batch = 8;
  double lr = 1e-3;
  std::vector<double> decay_at = {0.8, 0.9};  // fractions of iterations where lr /= 10
  int64_t source_frames_per_sequence = 60;    // frames taken from each sim-kitti train sequence
  int64_t val_frames_per_sequence = 40;
  int64_t source_sequences = 0, val_sequences = 0;  // > 0: only the first of the sim-kitti splits
  int64_t crop_w = 480, crop_h = 302;         // xMUDA's bottom crop, at the source camera's scale
  float hflip = 0.5f, color_jitter = 0.4f;
  float rotation_noise = 0.1f, flip_y = 0.5f;
  bool rotate_z = true, translate = true;
  bool class_weights = true;  // xMUDA's log-inverse-frequency weights in the cross-entropy
  int64_t checkpoint_every = 1000;
  uint64_t seed = 1;
};

struct Preset {
  std::string name;
  std::string classes = "s2s";  // the benchmark's class set (each benchmark its own source model)
  int64_t source_width = 1241, source_height = 376;   // sim-kitti camera
  int64_t target_width = 480, target_height = 302;    // target streams' camera
  int64_t target_frames_per_sequence = 0;             // 0: the stream's own
  Net2DConfig net2d;
  Net3DConfig net3d;
  PretrainRecipe pretrain;
  // What one adaptation run asks of a cluster node (comac table --slurm: cpus and memory per
  // task). Not part of any result: a run gives the same bits at any thread count.
  int64_t task_threads = 2, task_memory_mb = 4096;
  json::Value adapt;  // method settings ("comac": {...}, "tent": {...}); read by the methods
  json::Value source_json;  // the document it was read from, for dumps and checkpoints
};

// Every key of a preset document: read, written, checked and listed from this one table.
const settings::Schema<Preset>& preset_schema();
// "embedded", "paper", or a path to a JSON file.
Preset load_preset(const std::string& name_or_path);
Preset parse_preset(const json::Value& doc, const std::string& origin);
json::Value preset_to_json(const Preset& p);  // the full preset, every field written
std::vector<std::string> builtin_preset_names();
// The preset for another benchmark's class set (s2s, s2w): the same sizes and recipe, named
// "<name>-<classes>" when the classes differ from the preset's (each benchmark its own source
// model; comac table and comac pretrain --classes). Throws comac::Error for an unknown set.
Preset preset_for_classes(Preset p, const std::string& classes);
// The keys whose values differ between two presets' JSON (dotted paths), for a checkpoint
// loaded with another preset than the one it was trained with.
std::vector<std::string> preset_differences(const json::Value& a, const json::Value& b);

}  // namespace comac::models
