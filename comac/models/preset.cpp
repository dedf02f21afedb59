#include "comac/models/preset.h"

#include <cmath>
#include <limits>
#include <map>

#include "tensor/error.h"

namespace comac::models {

namespace {

// The paper's networks (METHODS.md section 3) and xMUDA's recipe (100k iterations, batch 8,
// Adam 1e-3, /10 at 80k and 90k); target frames at 480 x 302. "task" is what one adaptation
// run asks of a cluster node (comac table --slurm): a CoMAC run at this size peaked at 1.53 GB
// resident on 2 threads (12 frames), so 3 GB leaves room for long streams.
const char* kPaper = R"({
  "name": "paper",
  "classes": "s2s",
  "source_camera": [1241, 376],
  "target_camera": [480, 302],
  "target_frames_per_sequence": 0,
  "net2d": {"widths": [64, 128, 256, 512], "blocks": [3, 4, 6, 3], "dropout": 0.4, "dual_head": false},
  "net3d": {"m": 16, "levels": 7, "reps": 1, "scale": 20, "full_scale": 4096, "dual_head": false},
  "pretrain": {"iterations": 100000, "batch": 8, "lr": 0.001, "decay_at": [0.8, 0.9],
               "source_frames_per_sequence": 60, "val_frames_per_sequence": 40,
               "crop": [480, 302], "hflip": 0.5, "color_jitter": 0.4,
               "rotation_noise": 0.1, "flip_y": 0.5, "rotate_z": true, "translate": true,
               "checkpoint_every": 1000, "seed": 1},
  "task": {"threads": 2, "memory_mb": 3072},
  "adapt": {}
})";

// The default. Why these sizes: pre-training must finish in <= 10 minutes on 2 cores and a
// CoMAC frame (teacher on the raw input and every view, student step, for both modalities)
// must take <= 100 ms. So: the source camera at half KITTI size (620 x 188) with xMUDA's crop
// at half scale (240 x 151); targets at 240 x 151; a narrow ResNet-18-like 2D net (one block
// per stage, widths 16..128: ~1.2 GFLOP per forward); a UNetSCN with m = 8 and 5 levels on
// 10 cm voxels (scale 10: a fourth of the 5 cm voxels); 2,400 iterations of batch 2. CoMAC at
// this size: the queues scaled with the points per frame (about 5k in view, a fourth of the
// paper's 20k: N_q 1024, N_enq 50) and fewer views than the paper's 4 x 5 (2 resizes, 3
// rotations; its Table 2 finds the 3D views matter most), so that a frame fits in 100 ms.
// The streams are short (20 frames a sequence, 240 in s2s, against the paper's thousands), so
// the teacher's EMA is faster (lambda_s 0.99: a time constant of 100 frames instead of 1,000)
// and the learning rate higher (1e-3 instead of 1.25e-5: `comac sweep` over 1e-4..3e-3 found it
// best on s2s; the scores move by less than one point across that range). Every baseline's
// learning rate is the better of 1e-4 and 1e-3 in the same sweep on s2s, as the paper tuned all.
// A run's task: 2 threads, 1 GB (the 10,000-frame soak peaks at 333 MB resident).
const char* kEmbedded = R"({
  "name": "embedded",
  "classes": "s2s",
  "source_camera": [620, 188],
  "target_camera": [240, 151],
  "target_frames_per_sequence": 20,
  "net2d": {"widths": [16, 32, 64, 128], "blocks": [1, 1, 1, 1], "dropout": 0.4, "dual_head": false},
  "net3d": {"m": 8, "levels": 5, "reps": 1, "scale": 10, "full_scale": 4096, "dual_head": false},
  "pretrain": {"iterations": 2400, "batch": 2, "lr": 0.001, "decay_at": [0.8, 0.9],
               "source_frames_per_sequence": 16, "val_frames_per_sequence": 8,
               "crop": [240, 151], "hflip": 0.5, "color_jitter": 0.4,
               "rotation_noise": 0.1, "flip_y": 0.5, "rotate_z": true, "translate": true,
               "checkpoint_every": 400, "seed": 1},
  "task": {"threads": 2, "memory_mb": 1024},
  "adapt": {"comac": {"n_q": 1024, "n_enq": 50, "resize": [0.5, 0.75], "rotate": [90, 180, 270],
                      "lr": 1e-3, "lambda_s": 0.99},
            "tent": {"lr": 1e-4}, "pslabel": {"lr": 1e-3}, "xmuda_pl": {"lr": 1e-3}, "mmtta": {"lr": 1e-3},
            "mmtta_rs": {"lr": 1e-3}, "cotta": {"lr": 1e-4}, "eata": {"lr": 1e-3}, "eta": {"lr": 1e-3}}
})";

const std::map<std::string, const char*>& builtins() {
  static const std::map<std::string, const char*> m = {{"paper", kPaper}, {"embedded", kEmbedded}};
  return m;
}

// Every number is range-checked before it is cast to its field's type: a value outside the
// range would be undefined behaviour (float -> int of 1e300) or a silent wrap (int64 -> int).
constexpr double kMaxExactInt = 9007199254740992.0;  // 2^53

int64_t checked_int(const json::ConfigReader& r, const std::string& key, double d, int64_t lo, int64_t hi) {
  COMAC_CHECK(std::isfinite(d) && std::fabs(d) <= kMaxExactInt && std::floor(d) == d, r.where(), ": key '", key,
              "' holds ", d, ", expected an integer");
  const int64_t v = static_cast<int64_t>(d);
  COMAC_CHECK(v >= lo && v <= hi, r.where(), ": key '", key, "' is ", v, ", expected ", lo, " .. ", hi);
  return v;
}

int64_t int_in(json::ConfigReader& r, const std::string& key, int64_t fallback, int64_t lo, int64_t hi) {
  return r.has(key) ? checked_int(r, key, r.number(key), lo, hi) : fallback;
}

double number_in(json::ConfigReader& r, const std::string& key, double fallback, double lo, double hi) {
  if (!r.has(key)) return fallback;
  double d = r.number(key);
  COMAC_CHECK(d >= lo && d <= hi, r.where(), ": key '", key, "' is ", d, ", expected ", lo, " .. ", hi);
  return d;
}

// A float field: checked after the cast (in float), so that the value written back reads back.
float float_in(json::ConfigReader& r, const std::string& key, float fallback, float lo, float hi) {
  if (!r.has(key)) return fallback;
  double d = r.number(key);
  COMAC_CHECK(std::fabs(d) <= std::numeric_limits<float>::max(), r.where(), ": key '", key, "' is ", d,
              ", expected ", lo, " .. ", hi);
  const float f = static_cast<float>(d);
  COMAC_CHECK(f >= lo && f <= hi, r.where(), ": key '", key, "' is ", d, ", expected ", lo, " .. ", hi);
  return f;
}

std::vector<int64_t> ints(json::ConfigReader& r, const std::string& key, const std::vector<int64_t>& fb,
                          int64_t lo, int64_t hi) {
  std::vector<double> fbd(fb.begin(), fb.end());
  std::vector<double> v = r.numbers(key, fbd);
  std::vector<int64_t> out;
  for (double d : v) out.push_back(checked_int(r, key, d, lo, hi));
  return out;
}

constexpr int64_t kMaxSide = 16384;           // image and crop sides
constexpr int64_t kMaxFrames = int64_t{1} << 40;

void pair(json::ConfigReader& r, const std::string& key, int64_t& w, int64_t& h) {
  if (!r.has(key)) return;
  std::vector<int64_t> v = ints(r, key, {}, 1, kMaxSide);
  COMAC_CHECK(v.size() == 2, r.where(), ": key '", key, "' must be [width, height]");
  w = v[0];
  h = v[1];
}

void collect_differences(const json::Value& a, const json::Value& b, const std::string& path,
                         std::vector<std::string>& out) {
  if (a.is_object() && b.is_object()) {
    for (auto& [k, v] : a.items()) {
      const std::string p = path.empty() ? k : path + "." + k;
      if (!b.has(k)) out.push_back(p + " (only in the first)");
      else collect_differences(v, b.at(k), p, out);
    }
    for (auto& [k, v] : b.items())
      if (!a.has(k)) out.push_back((path.empty() ? k : path + "." + k) + " (only in the second)");
    return;
  }
  if (a.dump(-1) != b.dump(-1)) out.push_back(path + ": " + a.dump(-1) + " vs " + b.dump(-1));
}

}  // namespace

std::vector<std::string> builtin_preset_names() { return {"embedded", "paper"}; }

Preset parse_preset(const json::Value& doc, const std::string& origin) {
  Preset p;
  json::ConfigReader r(doc, origin);
  p.name = r.string("name");
  p.classes = r.string("classes", p.classes);
  COMAC_CHECK(p.classes == "s2s" || p.classes == "s2w", origin, ": key 'classes' is '", p.classes,
              "', expected s2s or s2w");
  pair(r, "source_camera", p.source_width, p.source_height);
  pair(r, "target_camera", p.target_width, p.target_height);
  p.target_frames_per_sequence = int_in(r, "target_frames_per_sequence", 0, 0, kMaxFrames);
  {
    json::ConfigReader n = r.section("net2d");
    p.net2d.unet.widths = ints(n, "widths", p.net2d.unet.widths, 1, 4096);
    p.net2d.unet.blocks = ints(n, "blocks", p.net2d.unet.blocks, 1, 64);
    COMAC_CHECK(p.net2d.unet.widths.size() == 4 && p.net2d.unet.blocks.size() == 4, origin,
                ": net2d.widths and net2d.blocks need 4 entries each");
    p.net2d.unet.dropout = float_in(n, "dropout", p.net2d.unet.dropout, 0.0f, 0.99f);
    p.net2d.dual_head = n.boolean("dual_head", false);
    n.finish();
  }
  {
    json::ConfigReader n = r.section("net3d");
    p.net3d.scn.m = int_in(n, "m", p.net3d.scn.m, 1, 1024);
    p.net3d.scn.levels = static_cast<int>(int_in(n, "levels", p.net3d.scn.levels, 1, 16));
    p.net3d.scn.reps = static_cast<int>(int_in(n, "reps", p.net3d.scn.reps, 1, 16));
    p.net3d.scn.voxelize.scale = float_in(n, "scale", p.net3d.scn.voxelize.scale, 1e-3f, 1e4f);
    p.net3d.scn.voxelize.full_scale = int_in(n, "full_scale", p.net3d.scn.voxelize.full_scale, 1, int64_t{1} << 20);
    p.net3d.dual_head = n.boolean("dual_head", false);
    n.finish();
  }
  {
    json::ConfigReader t = r.section("pretrain");
    PretrainRecipe& q = p.pretrain;
    q.iterations = int_in(t, "iterations", q.iterations, 1, int64_t{1} << 40);
    q.batch = int_in(t, "batch", q.batch, 1, 4096);
    q.lr = number_in(t, "lr", q.lr, 1e-12, 1e3);
    q.decay_at = t.numbers("decay_at", q.decay_at);
    for (double f : q.decay_at)
      COMAC_CHECK(f >= 0.0 && f <= 1.0, t.where(), ": key 'decay_at' holds ", f, ", expected fractions in 0 .. 1");
    q.source_frames_per_sequence = int_in(t, "source_frames_per_sequence", q.source_frames_per_sequence, 0, kMaxFrames);
    q.val_frames_per_sequence = int_in(t, "val_frames_per_sequence", q.val_frames_per_sequence, 0, kMaxFrames);
    q.source_sequences = int_in(t, "source_sequences", q.source_sequences, 0, 1 << 20);
    q.val_sequences = int_in(t, "val_sequences", q.val_sequences, 0, 1 << 20);
    pair(t, "crop", q.crop_w, q.crop_h);
    q.hflip = float_in(t, "hflip", q.hflip, 0.0f, 1.0f);
    q.color_jitter = float_in(t, "color_jitter", q.color_jitter, 0.0f, 1.0f);
    q.rotation_noise = float_in(t, "rotation_noise", q.rotation_noise, 0.0f, 1e3f);
    q.flip_y = float_in(t, "flip_y", q.flip_y, 0.0f, 1.0f);
    q.rotate_z = t.boolean("rotate_z", q.rotate_z);
    q.translate = t.boolean("translate", q.translate);
    q.class_weights = t.boolean("class_weights", q.class_weights);
    q.checkpoint_every = int_in(t, "checkpoint_every", q.checkpoint_every, 0, int64_t{1} << 40);  // 0: never
    q.seed = static_cast<uint64_t>(int_in(t, "seed", static_cast<int64_t>(q.seed), 0, int64_t{1} << 53));
    t.finish();
  }
  if (r.has("task")) {
    json::ConfigReader t = r.section("task");
    p.task_threads = int_in(t, "threads", p.task_threads, 1, 4096);
    p.task_memory_mb = int_in(t, "memory_mb", p.task_memory_mb, 1, int64_t{1} << 30);
    t.finish();
  }
  p.adapt = r.has("adapt") ? r.value("adapt") : json::Value::object();
  r.finish();
  const int64_t classes = p.classes == "s2s" || p.classes == "s2w" ? 11 : 0;
  p.net2d.classes = classes;
  p.net3d.classes = classes;
  p.source_json = doc;
  return p;
}

Preset load_preset(const std::string& name_or_path) {
  auto it = builtins().find(name_or_path);
  if (it != builtins().end()) return parse_preset(json::parse(it->second, "preset " + it->first), "preset " + it->first);
  COMAC_CHECK(name_or_path.find('/') != std::string::npos || name_or_path.find(".json") != std::string::npos,
              "unknown preset '", name_or_path, "' (built in: embedded, paper; or a path to a .json file)");
  return parse_preset(json::parse_file(name_or_path), name_or_path);
}

json::Value preset_to_json(const Preset& p) {
  json::Value v = json::Value::object();
  auto arr = [](const std::vector<int64_t>& xs) {
    json::Value a = json::Value::array();
    for (int64_t x : xs) a.push_back(json::Value(x));
    return a;
  };
  v["name"] = p.name;
  v["classes"] = p.classes;
  v["source_camera"] = arr({p.source_width, p.source_height});
  v["target_camera"] = arr({p.target_width, p.target_height});
  v["target_frames_per_sequence"] = p.target_frames_per_sequence;
  json::Value& n2 = v["net2d"];
  n2["widths"] = arr(p.net2d.unet.widths);
  n2["blocks"] = arr(p.net2d.unet.blocks);
  n2["dropout"] = static_cast<double>(p.net2d.unet.dropout);
  n2["dual_head"] = p.net2d.dual_head;
  json::Value& n3 = v["net3d"];
  n3["m"] = p.net3d.scn.m;
  n3["levels"] = static_cast<int64_t>(p.net3d.scn.levels);
  n3["reps"] = static_cast<int64_t>(p.net3d.scn.reps);
  n3["scale"] = static_cast<double>(p.net3d.scn.voxelize.scale);
  n3["full_scale"] = p.net3d.scn.voxelize.full_scale;
  n3["dual_head"] = p.net3d.dual_head;
  const PretrainRecipe& q = p.pretrain;
  json::Value& t = v["pretrain"];
  t["iterations"] = q.iterations;
  t["batch"] = q.batch;
  t["lr"] = q.lr;
  json::Value d = json::Value::array();
  for (double x : q.decay_at) d.push_back(x);
  t["decay_at"] = d;
  t["source_frames_per_sequence"] = q.source_frames_per_sequence;
  t["val_frames_per_sequence"] = q.val_frames_per_sequence;
  t["source_sequences"] = q.source_sequences;
  t["val_sequences"] = q.val_sequences;
  t["crop"] = arr({q.crop_w, q.crop_h});
  t["hflip"] = static_cast<double>(q.hflip);
  t["color_jitter"] = static_cast<double>(q.color_jitter);
  t["rotation_noise"] = static_cast<double>(q.rotation_noise);
  t["flip_y"] = static_cast<double>(q.flip_y);
  t["rotate_z"] = q.rotate_z;
  t["translate"] = q.translate;
  t["class_weights"] = q.class_weights;
  t["checkpoint_every"] = q.checkpoint_every;
  t["seed"] = static_cast<int64_t>(q.seed);
  json::Value& task = v["task"];
  task["threads"] = p.task_threads;
  task["memory_mb"] = p.task_memory_mb;
  v["adapt"] = p.adapt;
  return v;
}

std::vector<std::string> preset_differences(const json::Value& a, const json::Value& b) {
  std::vector<std::string> out;
  collect_differences(a, b, "", out);
  return out;
}

}  // namespace comac::models
