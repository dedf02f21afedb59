// The preset's field table: every key of a preset document, its range and meaning. Reading a
// preset, writing it back (dumps, checkpoints) and `comac settings --method preset` derive
// from it; the defaults are the structs' initialisers (the paper's sizes).
#include "comac/models/preset.h"

namespace comac::models {

namespace {

using namespace settings;
constexpr double kMaxSide = 16384;                    // image and crop sides
constexpr double kMaxCount = 1099511627776.0;         // 2^40: frames, iterations
constexpr double kMaxSeed = 9007199254740992.0;       // 2^53: what a JSON number holds exactly

Schema<Net2DConfig> net2d_schema() {
  Schema<Net2DConfig> t("net2d");
  t.integers("widths", COMAC_FIELD(unet.widths), between(1, 4096), "channels of the 4 ResNet stages", 4)
      .integers("blocks", COMAC_FIELD(unet.blocks), between(1, 64), "basic blocks per stage", 4)
      .number<float>("dropout", COMAC_FIELD(unet.dropout), between(0, 0.99), "dropout before the classifier")
      .boolean("dual_head", COMAC_FIELD(dual_head), "xMUDA's second (cross-modal) head");
  return t;
}

Schema<Net3DConfig> net3d_schema() {
  Schema<Net3DConfig> t("net3d");
  t.integer("m", COMAC_FIELD(scn.m), between(1, 1024), "UNetSCN planes of the first level")
      .integer("levels", COMAC_FIELD(scn.levels), between(1, 16), "UNetSCN levels")
      .integer("reps", COMAC_FIELD(scn.reps), between(1, 16), "blocks per level side")
      .number<float>("scale", COMAC_FIELD(scn.voxelize.scale), between(1e-3, 1e4), "voxels per metre")
      .integer("full_scale", COMAC_FIELD(scn.voxelize.full_scale), between(1, 1048576), "voxel grid extent per axis")
      .boolean("dual_head", COMAC_FIELD(dual_head), "xMUDA's second (cross-modal) head");
  return t;
}

Schema<PretrainRecipe> pretrain_schema() {
  Schema<PretrainRecipe> t("pretrain");
  t.integer("iterations", COMAC_FIELD(iterations), between(1, kMaxCount), "pre-training iterations")
      .integer("batch", COMAC_FIELD(batch), between(1, 4096), "frames per iteration")
      .number<double>("lr", COMAC_FIELD(lr), between(1e-12, 1e3), "Adam learning rate")
      .numbers("decay_at", COMAC_FIELD(decay_at), between(0, 1), "fractions of the iterations where lr /= 10")
      .integer("source_frames_per_sequence", COMAC_FIELD(source_frames_per_sequence), between(0, kMaxCount),
               "frames taken from each sim-kitti train sequence")
      .integer("val_frames_per_sequence", COMAC_FIELD(val_frames_per_sequence), between(0, kMaxCount),
               "frames taken from each sim-kitti val sequence")
      .integer("source_sequences", COMAC_FIELD(source_sequences), between(0, 1048576),
               "> 0: only the first of the train sequences")
      .integer("val_sequences", COMAC_FIELD(val_sequences), between(0, 1048576),
               "> 0: only the first of the val sequences")
      .integer_pair("crop", COMAC_FIELD(crop_w), COMAC_FIELD(crop_h), between(1, kMaxSide),
                    "xMUDA's bottom crop [width, height] at the source camera's scale")
      .number<float>("hflip", COMAC_FIELD(hflip), between(0, 1), "probability of a horizontal image flip")
      .number<float>("color_jitter", COMAC_FIELD(color_jitter), between(0, 1), "colour jitter strength")
      .number<float>("rotation_noise", COMAC_FIELD(rotation_noise), between(0, 1e3), "3D rotation noise")
      .number<float>("flip_y", COMAC_FIELD(flip_y), between(0, 1), "probability of a 3D flip of y")
      .boolean("rotate_z", COMAC_FIELD(rotate_z), "random 3D rotation about z")
      .boolean("translate", COMAC_FIELD(translate), "random voxel translation")
      .boolean("class_weights", COMAC_FIELD(class_weights), "log-inverse-frequency class weights (xMUDA)")
      .integer("checkpoint_every", COMAC_FIELD(checkpoint_every), between(0, kMaxCount),
               "iterations between checkpoints (0: never)")
      .integer("seed", COMAC_FIELD(seed), between(0, kMaxSeed), "random seed of pre-training");
  return t;
}

Schema<Preset> task_schema() {
  Schema<Preset> t("task");
  t.integer("threads", COMAC_FIELD(task_threads), between(1, 4096), "CPUs one adaptation run asks of a cluster node")
      .integer("memory_mb", COMAC_FIELD(task_memory_mb), between(1, 1073741824), "memory it asks, MB");
  return t;
}

}  // namespace

const settings::Schema<Preset>& preset_schema() {
  static const Schema<Preset> s = [] {
    Schema<Preset> t("preset");
    t.text("name", COMAC_FIELD(name), "the preset's name", /*required=*/true)
        .choice<std::string>("classes", COMAC_FIELD(classes), {{"s2s", "s2s"}, {"s2w", "s2w"}},
                             "the benchmark's class set (each benchmark its own source model)")
        .integer_pair("source_camera", COMAC_FIELD(source_width), COMAC_FIELD(source_height), between(1, kMaxSide),
                      "sim-kitti camera [width, height]")
        .integer_pair("target_camera", COMAC_FIELD(target_width), COMAC_FIELD(target_height), between(1, kMaxSide),
                      "target streams' camera [width, height]")
        .integer("target_frames_per_sequence", COMAC_FIELD(target_frames_per_sequence), between(0, kMaxCount),
                 "frames per target sequence (0: the stream's own)")
        .section("net2d", net2d_schema(), COMAC_FIELD(net2d), true, "the 2D network")
        .section("net3d", net3d_schema(), COMAC_FIELD(net3d), true, "the 3D network")
        .section("pretrain", pretrain_schema(), COMAC_FIELD(pretrain), true, "the pre-training recipe")
        .section("task", task_schema(), [](auto& p) -> auto& { return p; }, false,
                 "what one run asks of a cluster node (comac table --slurm)")
        .object("adapt", COMAC_FIELD(adapt), "method settings over their defaults: {\"comac\": {...}, ...}");
    return t;
  }();
  return s;
}

}  // namespace comac::models
