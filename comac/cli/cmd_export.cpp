// comac export-frame: one frame of a benchmark stream and CoMAC's state before that frame, as
// checkpoints another program can read (peers/reference_frame.py, the PyTorch reference of one
// CoMAC frame): OUT/frame.ckpt holds the frame (data/io/frame_checkpoint.h), OUT/state.ckpt the
// method's whole state (ComacMethod::save_state: both nets, Adam moments, queues, bank,
// centroids, generator) plus, as metadata, the method's settings and the first uniform draw of
// its generator, which is the frame's restoring flag gamma_t (p_rs), so that the reference
// needs no copy of our generator.
#include <cstdio>
#include <filesystem>

#include "autograd/checkpoint.h"
#include "comac/cli/args.h"
#include "comac/cli/export_meta.h"
#include "comac/data/io/frame_checkpoint.h"
#include "comac/data/stream.h"
#include "comac/data/stream_config.h"
#include "comac/methods/common/state_io.h"
#include "comac/methods/method.h"
#include "comac/models/adapt_settings.h"
#include "tensor/error.h"
#include "tensor/random.h"

namespace comac::cli {

int cmd_export_frame(int argc, char** argv) {
  Args args("export-frame", "one stream frame and CoMAC's state before it, as checkpoints (for peers/)");
  args.option("checkpoint", "checkpoints/embedded/source.ckpt", "source checkpoint")
      .option("bench", "s2s", "benchmark: s2s, s2w or sim-kitti")
      .option("frame", "0", "index of the frame in the stream's play order")
      .option("seed", "1", "the method's seed (its queues' bank and generator)")
      .option("out", "", "output folder (frame.ckpt, state.ckpt)")
      .threads();
  if (!args.parse(argc, argv)) return 0;
  const std::string out = args.get("out");
  COMAC_CHECK(!out.empty(), "comac export-frame: --out DIR is required");
  const int64_t index = args.get_int("frame");
  COMAC_CHECK(index >= 0, "comac export-frame: --frame ", index, " must be >= 0");
  const models::SourceModel source = models::load_source_for_adapt(args.get("checkpoint"));
  data::StreamOptions opts;  // the size adaptation runs at
  opts.width = source.preset.target_width;
  opts.height = source.preset.target_height;
  data::Stream stream(data::builtin_stream(args.get("bench")), opts);
  stream.seek(index);
  data::Frame frame;
  COMAC_CHECK(stream.next(frame), "comac export-frame: the stream has no frame ", index);

  const uint64_t seed = static_cast<uint64_t>(args.get_int("seed"));
  auto method = methods::make_method("comac", source, models::method_adapt_settings(source.preset, "comac"), seed);
  ag::Checkpoint state;
  method->save_state(state);
  Rng rng;
  methods::load_rng(state, "comac.rng", rng);
  char u[32];
  std::snprintf(u, sizeof u, "%.17g", rng.uniform());
  state.set_meta("export.gamma_uniform", u);
  state.set_meta("export.settings", method->settings().dump(-1));
  state.set_meta("export.seed", std::to_string(seed));
  state.set_meta("export.checkpoint", args.get("checkpoint"));
  put_voxel_meta(state, source.preset);  // Net3D's voxels

  ag::Checkpoint fck;
  data::put_frame(fck, "frame", frame);
  fck.set_meta("export.bench", args.get("bench"));
  fck.set_meta("export.frame", std::to_string(index));
  std::filesystem::create_directories(out);
  fck.save(out + "/frame.ckpt");
  state.save(out + "/state.ckpt");
  std::printf("%s/frame.ckpt: %s frame %lld, %lld points, %lld x %lld\n%s/state.ckpt: seed %llu, gamma draw %s\n",
              out.c_str(), frame.sequence.c_str(), static_cast<long long>(frame.index),
              static_cast<long long>(frame.num_points()), static_cast<long long>(frame.height),
              static_cast<long long>(frame.width), out.c_str(), static_cast<unsigned long long>(seed), u);
  return 0;
}

}  // namespace comac::cli
