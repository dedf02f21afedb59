#include "comac/cli/commands.h"

#include <cstdio>
#include <cstring>
#include <exception>

#include "comac/register_all.h"
#include "comac/version.h"
#include "tensor/error.h"
#include "tensor/threads.h"

namespace comac::cli {

// One declaration per subcommand file.
int cmd_train_toy(int argc, char** argv);
int cmd_sim(int argc, char** argv);
int cmd_pretrain(int argc, char** argv);
int cmd_eval(int argc, char** argv);
int cmd_adapt(int argc, char** argv);
int cmd_demo(int argc, char** argv);
int cmd_table(int argc, char** argv);
int cmd_sweep(int argc, char** argv);
int cmd_soak(int argc, char** argv);
int cmd_settings(int argc, char** argv);
int cmd_export_frame(int argc, char** argv);
int cmd_peak(int argc, char** argv);
int cmd_flops(int argc, char** argv);

const std::vector<Command>& commands() {
  static const std::vector<Command> list = {
      {"pretrain", "pre-train the source models of a preset on the simulated source domain", cmd_pretrain},
      {"demo", "the main job: pre-train (or reuse) the source models, then Source vs CoMAC over s2s", cmd_demo},
      {"table", "every method over s2s and s2w, forward and reversed: the paper's Table 1 (--ablations too)", cmd_table},
      {"sweep", "search learning rates for a method and report the best", cmd_sweep},
      {"soak", "long adaptation run: checks flat memory, no steady-state allocation, flat ms/frame", cmd_soak},
      {"adapt", "adapt the source models over a benchmark stream (CoMAC or a baseline) and score it one-pass", cmd_adapt},
      {"settings", "list each method's settings (key, default, allowed values, meaning) and a preset's overrides", cmd_settings},
      {"eval", "score source models without adaptation over a benchmark stream or a SemanticKITTI folder", cmd_eval},
      {"sim", "render a benchmark stream (sim-kitti, s2s, s2w): pictures, PLY, SemanticKITTI layout", cmd_sim},
      {"export-frame", "one stream frame and CoMAC's state before it, as checkpoints (for the PyTorch reference)", cmd_export_frame},
      {"peak", "the host's measured ceilings for the roofline: GEMM GFLOP/s and triad GB/s at 1 and 2 threads", cmd_peak},
      {"flops", "FLOPs and bytes of one forward of a preset's 2D and 3D networks on a frame (the roofline's counter)", cmd_flops},
      {"train-toy", "train a small 2D segmentation net on a synthetic task (engine smoke test)", cmd_train_toy},
  };
  return list;
}

namespace {
void print_help() {
  std::printf("comac %s: multi-modal continual test-time adaptation for 3D semantic segmentation\n\n",
              version());
  std::printf("usage: comac <command> [options]   (comac <command> --help for its options)\n\ncommands:\n");
  for (auto& c : commands()) std::printf("  %-12s %s\n", c.name, c.summary);
  std::printf("\nglobal: --help, --version; threads: COMAC_THREADS (default 2) or --threads N\n");
}
}  // namespace

int run_main(int argc, char** argv) {
  try {
    register_all();  // the tool links every library
    if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h") ||
        !std::strcmp(argv[1], "help")) {
      print_help();
      return 0;
    }
    if (!std::strcmp(argv[1], "--version")) {
      std::printf("comac %s (built for %s)\n", version(), build_arch());
      return 0;
    }
    for (auto& c : commands())
      if (!std::strcmp(argv[1], c.name)) return c.run(argc - 2, argv + 2);
    std::fprintf(stderr, "comac: error: unknown command '%s' (see comac --help)\n", argv[1]);
    return 2;
  } catch (const Error& e) {
    std::fprintf(stderr, "comac: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "comac: internal error: %s\n", e.what());
    return 1;
  }
}

}  // namespace comac::cli
