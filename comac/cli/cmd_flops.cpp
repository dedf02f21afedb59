// comac flops: the work counter's count (tensor/work_counter.h) of one forward of a preset's 2D
// and 3D networks on a benchmark frame, as the adapting teacher runs them (frame BN statistics,
// no dropout, no gradient): all FLOPs, of them those in contractions (convolutions, sparse
// convolutions, the linear heads: what PyTorch's FlopCounterMode counts), and the bytes moved
// at least. --export DIR writes the frame and the networks' weights as checkpoints, so that an
// independent counter can count the same two forwards (peers/flops_check.py does, with
// FlopCounterMode on the PyTorch networks of peers/comac_nets.py).
#include <cstdio>
#include <filesystem>
#include <utility>

#include "autograd/checkpoint.h"
#include "autograd/tape.h"
#include "comac/cli/args.h"
#include "comac/cli/export_meta.h"
#include "comac/cli/options.h"
#include "comac/data/io/frame_checkpoint.h"
#include "comac/data/stream.h"
#include "comac/data/stream_config.h"
#include "comac/methods/common/adapt_setup.h"
#include "comac/methods/common/adapted_model.h"
#include "comac/models/adapt_settings.h"
#include "comac/util/json.h"
#include "tensor/error.h"
#include "tensor/work_counter.h"

namespace comac::cli {

namespace {

json::Value work_json(const work::Work& w) {
  json::Value v = json::Value::object();
  v["flops"] = w.flops;
  v["contraction_flops"] = w.contraction_flops;
  v["bytes"] = w.bytes;
  return v;
}

}  // namespace

int cmd_flops(int argc, char** argv) {
  Args args = command_args("flops", "FLOPs and bytes of one forward of a preset's 2D and 3D networks on a frame");
  if (!args.parse(argc, argv)) return 0;
  // The arguments first, before any network is built.
  const int64_t index = args.get_int("frame");
  COMAC_CHECK(index >= 0, "comac flops: --frame ", index, " must be >= 0");
  data::StreamConfig config = data::builtin_stream(args.get("bench"));
  const std::string ckpt = args.get("ckpt");
  // FLOPs depend on the shapes only: a preset's fresh networks count as its trained ones.
  models::SourceModel m = ckpt.empty() ? models::SourceModel::create(models::load_preset(args.get("preset")), 1)
                                       : models::load_source_for_adapt(ckpt);
  methods::prepare_frozen(m, false);  // the adapting teacher's forward: frame statistics, no dropout
  data::StreamOptions opts;           // the size adaptation runs at
  opts.width = m.preset.target_width;
  opts.height = m.preset.target_height;
  data::Stream stream(std::move(config), opts);
  stream.seek(index);
  data::Frame f;
  COMAC_CHECK(stream.next(f), "comac flops: the ", args.get("bench"), " stream has no frame ", index);

  work::Work w2, w3;
  {
    ag::NoGradGuard ng;
    {
      work::Sink s(w2);
      m.net2d->forward(f.image, f.pixels);
    }
    work::Sink s(w3);
    m.net3d->forward(f.points);
  }
  json::Value out = json::Value::object();
  out["preset"] = m.preset.name;
  out["bench"] = args.get("bench");
  out["frame"] = index;
  out["points"] = f.num_points();
  out["height"] = f.height;
  out["width"] = f.width;
  out["net2d"] = work_json(w2);
  out["net3d"] = work_json(w3);
  std::printf("comac flops: preset %s, %s frame %lld (%s), %lld points, a %lld x %lld image; a multiply-add "
              "counts 2\n| network | GFLOP | of it in contractions | element work | MB moved at least |\n"
              "|---|---|---|---|---|\n",
              m.preset.name.c_str(), args.get("bench").c_str(), static_cast<long long>(index), f.sequence.c_str(),
              static_cast<long long>(f.num_points()), static_cast<long long>(f.height),
              static_cast<long long>(f.width));
  for (const auto& [name, w] : {std::pair<const char*, const work::Work&>{"2D (UNetResNet)", w2}, {"3D (UNetSCN)", w3}})
    std::printf("| %s | %.4f | %.4f | %.2f%% | %.1f |\n", name, w.flops / 1e9, w.contraction_flops / 1e9,
                w.flops ? 100.0 * static_cast<double>(w.flops - w.contraction_flops) / static_cast<double>(w.flops) : 0.0,
                w.bytes / 1e6);

  const std::string dir = args.get("export");
  if (!dir.empty()) {
    std::filesystem::create_directories(dir);
    ag::Checkpoint fck, nck;
    data::put_frame(fck, "frame", f);
    fck.set_meta("export.bench", args.get("bench"));
    fck.set_meta("export.frame", std::to_string(index));
    fck.save(dir + "/frame.ckpt");
    methods::put_model(nck, "teacher", m);  // the names peers/ reads (as in export-frame's state)
    put_voxel_meta(nck, m.preset);
    nck.set_meta("export.preset", m.preset.name);
    nck.save(dir + "/nets.ckpt");
    out["export"] = dir;
  }
  const std::string js = args.get("json");
  if (!js.empty()) json::write_file(js, out);
  return 0;
}

}  // namespace comac::cli
