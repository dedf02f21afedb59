#include "comac/cli/options.h"

#include <string>

#include "comac/cli/commands.h"
#include "tensor/error.h"

namespace comac::cli {

namespace {

enum class Kind { Value, Flag, List, Threads };  // Threads: this process's --threads (Args::threads)

struct Row {
  const char* commands;  // the commands that take it, separated by commas
  Kind kind;
  const char *name, *value, *help;
};

constexpr Kind V = Kind::Value, F = Kind::Flag, L = Kind::List, T = Kind::Threads;

// Grouped by what they are about; a command's --help lists its rows in this order.
const Row kRows[] = {
    // What runs: the methods, the source models, the benchmark stream.
    {"adapt", V, "method", "comac", "method, or several separated by commas (source, comac, ...)"},
    {"soak", V, "method", "comac", "method"},
    {"sweep", V, "method", "", "method (required)"},
    {"sweep", V, "lrs", "1e-6,1e-5,1e-4,1e-3", "learning rates to try"},
    {"table,pretrain,demo,flops", V, "preset", "embedded", "preset: embedded, paper or a .json file"},
    {"adapt,sweep,demo,flops", V, "bench", "s2s", "benchmark: s2s or s2w"},
    {"soak", V, "bench", "s2s", "benchmark whose frames are replayed"},
    {"table", V, "bench", "s2s,s2w", "benchmarks"},
    {"eval", V, "bench", "s2s", "benchmark stream: s2s, s2w, sim-kitti (its val split)"},
    {"sim", V, "bench", "s2s", "benchmark: sim-kitti, s2s or s2w"},
    {"table", V, "methods", "all", "methods (comma separated) or all"},
    {"demo", V, "methods", "source,comac", "methods side by side"},
    {"adapt,sweep", V, "ckpt", "", "source checkpoint (required)"},
    {"soak", V, "ckpt", "", "source checkpoint (default: checkpoints/embedded/source.ckpt)"},
    {"eval", V, "ckpt", "", "source checkpoint written by comac pretrain (required)"},
    {"flops", V, "ckpt", "", "count this source checkpoint's networks instead of the preset's (the counts depend on the shapes only)"},
    {"flops", V, "frame", "0", "index of the frame in the benchmark stream's play order"},
    {"table", V, "ckpt-s2s", "",
     "source checkpoint for s2s (default: checkpoints/<preset>/source.ckpt, else runs/<preset>/source.ckpt, "
     "pre-trained if absent)"},
    {"table", V, "ckpt-s2w", "",
     "source checkpoint for s2w (default: checkpoints/<preset>-s2w/source.ckpt, else runs/<preset>-s2w/source.ckpt)"},
    {"eval", V, "data", "", "instead of --bench: semantickitti:PATH (a sequence folder or a folder of them)"},
    {"sim", V, "split", "train", "sim-kitti split: train or val"},
    {"sim", V, "config", "", "a stream config file instead of --bench (see --print-config)"},
    {"sim", V, "classes", "", "class set override: s2s or s2w (sim-kitti serves both)"},
    {"pretrain", V, "classes", "",
     "class set of the source models, s2s or s2w (default: the preset's); another than the preset's names the "
     "models <preset>-<classes>, as comac table does"},
    {"sim", V, "sequence", "", "only this sequence (e.g. 02-Night)"},
    {"adapt,sweep,demo,table", V, "frames", "0", "frames per sequence (0: the preset's)"},
    {"eval", V, "frames", "0", "frames per sequence (0: the checkpoint preset's, or the stream's)"},
    {"sim", V, "frames", "5", "frames per sequence (0: as configured)"},
    {"soak", V, "frames", "10000", "frames to adapt on"},
    {"soak", V, "laps", "", "adapt on this many passes of the replayed stream instead of --frames"},
    {"soak", V, "warmup", "lap", "frames before the steady state is measured ('lap': one pass of the stream)"},
    {"soak", V, "window", "500", "frames per window (ms/frame and the xM mIoU of the window's frames)"},
    {"sim", V, "width", "0", "image width (0: as configured)"},
    {"sim", V, "height", "0", "image height (0: as configured)"},
    {"adapt,eval,sim", F, "reverse", "", "play the sequences in reverse order (the paper's 'rev' rows)"},
    {"eval", V, "norm", "eval", "norm statistics: eval (running, the source model as trained) or batch (per frame)"},
    // The settings (one grammar: util/settings_text.h; comac settings lists the keys).
    {"adapt,soak", V, "set", "", "settings overrides, e.g. comac.p_rs=0.3,comac.tau_cf=0.5 (comac settings lists the keys)"},
    {"table", V, "set", "", "settings overrides for every run, e.g. tent.lr=1e-4"},
    {"sweep", V, "set", "", "other settings overrides"},
    {"adapt", V, "seed", "1", "random seed of the methods"},
    {"adapt", V, "stream-seed", "1", "seed of the simulated scenes (1: the benchmark's own; others draw new scenes)"},
    {"table", V, "seeds", "1", "seeds, e.g. 1,2,3: every row runs once per seed and shows mean ± std"},
    {"table", V, "seed-of", "method", "what --seeds vary: method (its random draws), stream (the simulated scenes) or both"},
    // How a run runs (run_args.h reads them into methods::RunOptions).
    {"adapt", V, "state", "", "folder for the resumable adaptation state (written every --state-every frames)"},
    {"adapt", V, "state-every", "25", "frames between two state writes"},
    {"adapt", V, "collapse-guard", "0.95:20",
     "reset to the source model when one class takes FRACTION of the points for FRAMES frames (or off)"},
    {"adapt,soak", V, "reset-every", "0", "beyond the paper: reset to the source model every N frames (RDumb's fixed period; 0: off)"},
    {"adapt,soak", V, "drift-guard", "off", "beyond the paper: every EVERY frames compare the prediction with the never-adapted "
                                       "method's; reset when its EMA falls DROP below the early-run level (EVERY:DROP or off)"},
    {"adapt,soak", V, "headroom", "0.5",
     "tensor memory kept free beyond the largest frame, a fraction of it (tensor/storage.h)"},
    {"adapt", F, "etest", "", "also re-score every sequence at its end (E-Test)"},
    {"adapt", V, "realtime", "0",
     "sensor-rate protocol at HZ: a frame arriving while the method is busy is only predicted; reports adapted "
     "share and latency p50 / p99 (0: off)"},
    {"table", V, "realtime", "0", "every run under the sensor-rate protocol at HZ (comac adapt --realtime; 0: off)"},
    {"adapt", V, "cost-profile", "",
     "with --realtime: per-frame costs from this file (a results JSON of an earlier --realtime run, or {method: "
     "{predict_ms, step_ms}}) instead of the wall clock"},
    {"adapt", F, "async", "",
     "with --realtime: the asynchronous two-core mode (one thread predicts every frame on arrival, the other adapts "
     "on the newest frame and publishes its weights between predictions; no collapse guard)"},
    {"table", F, "async", "", "with --realtime: every run in the asynchronous two-core mode (comac adapt --async)"},
    {"adapt", V, "schedule", "",
     "with --async: follow the schedules recorded in this results JSON of an earlier --async run (the same bits as "
     "that run)"},
    {"adapt", V, "trace", "",
     "write a Chrome trace-event JSON of every stage of every frame on every thread to this file (open in "
     "ui.perfetto.dev or chrome://tracing)"},
    {"adapt,demo", V, "profile", "",
     "beyond the paper: write each method's roofline of a frame into this folder (PNG and CSV: every stage's "
     "GFLOP/s against its FLOP per byte under the host's measured ceilings, comac peak) and print its "
     "FLOP-bound time beside the measured one"},
    {"peak", F, "json", "", "print the ceilings as JSON"},
    {"peak", F, "remeasure", "", "measure again even if this build and host have a cached measurement"},
    {"adapt", F, "diagnostics", "",
     "record per frame the accuracy of the method's intermediate labels and its queues' state (analysis only; "
     "CoMAC), in the JSON and two charts"},
    // Where the results go.
    {"adapt", V, "out", "", "folder for the JSON / CSV / Markdown results (default: runs/adapt-<bench>)"},
    {"sweep", V, "out", "", "folder (default: runs/sweep-<method>-<bench>)"},
    {"table", V, "out", "", "results folder (default: results/<preset>; the runs go to its runs/)"},
    {"demo", V, "out", "",
     "run folder (default: runs/<preset>); the source models come from there or from checkpoints/<preset>"},
    {"pretrain", V, "out", "", "output folder (default: runs/<preset>)"},
    {"sim", V, "out", "", "output folder"},
    {"adapt", V, "name", "", "file stem of the results (default: <bench>[-rev])"},
    {"adapt", V, "label", "",
     "the table row this run fills, recorded in the results (default: the method; one method only)"},
    {"adapt", F, "skip-existing", "",
     "do nothing when the results JSON exists already (rerunning a table plan runs only what is missing)"},
    {"soak", V, "json", "", "write the figures to this file (default: runs/soak.json)"},
    {"soak", L, "plot", "",
     "draw the xM mIoU of each window of these soak results (JSON files, NAME=FILE to name a line) into --png, "
     "and stop (runs nothing)"},
    {"soak", V, "png", "runs/soak_miou.png", "with --plot: the picture"},
    {"eval", V, "json", "", "write the scores as JSON to this file"},
    {"flops", V, "json", "", "write the counts as JSON to this file"},
    {"flops", V, "export", "",
     "write the frame (frame.ckpt) and the networks' weights (nets.ckpt) into this folder, for an independent counter"},
    // Runs elsewhere and in parallel (table_plan.h, job_pool.h).
    {"table,sweep", V, "jobs", "1", "runs at once, each pinned to its own CPUs"},
    {"table,sweep", V, "threads", "", "threads per run (default: cores / jobs)"},
    {"table", V, "plan", "", "write the runs to FILE, one complete comac adapt command a line, and stop"},
    {"table", V, "slurm", "",
     "write a Slurm array job FILE.sbatch running the plan (with --plan FILE, else beside it), and stop"},
    {"table", V, "comac", "build/bin/comac", "how the plan's lines call comac, from where they run"},
    {"table", L, "collect", "", "build the table from the results in these folders (runs nothing)"},
    {"table", V, "cost-bench", "",
     "the cost-gain picture's ms/frame from this Google Benchmark JSON of bench_comac's BM_MethodFrame (every method timed side by side on one host) instead of each run's wall clock"},
    {"table", F, "allow-mixed", "", "count results of another commit, checkpoint, settings or build (the table says so)"},
    {"table", F, "no-rev", "", "skip the reversed rows (TENT, MMTTA-rs and CoMAC rev in the paper; Latte and comac-static rev beyond it)"},
    {"table", F, "ablations", "", "add the ablation and sensitivity variants of CoMAC (Fig. 3, Table 3) on s2s"},
    {"table", F, "only-ablations", "", "only the ablation table"},
    // Pre-training and the toy net.
    {"pretrain", V, "iterations", "0", "override the preset's iteration count (0: the preset's)"},
    {"pretrain", F, "no-resume", "", "start over even if an interrupted run's state is in the output folder"},
    {"demo", F, "retrain", "", "pre-train again even if a matching checkpoint exists"},
    {"train-toy", V, "steps", "300", "Adam steps"},
    {"train-toy", V, "batch", "4", "images per step"},
    {"train-toy", V, "size", "32", "image side in pixels"},
    {"train-toy", V, "lr", "0.003", "Adam learning rate"},
    {"train-toy", V, "seed", "1", "random seed"},
    // The simulator's outputs.
    {"sim", F, "kitti", "", "also write the stream in the SemanticKITTI layout under OUT/semantickitti"},
    {"sim", F, "no-pictures", "", "do not write the per-frame pictures and PLY"},
    {"sim", F, "probe", "", "print the probe measures (contrast, returns) per frame"},
    {"sim", F, "print-config", "", "print the stream config and exit"},
    {"sim", F, "list", "", "list conditions, styles, sensor presets, streams and exit"},
    {"adapt,soak,demo,eval,sim,pretrain,train-toy", T, "threads", "", ""},
};

bool takes(const Row& r, const std::string& command) {
  for (const std::string& w : split_list(r.commands))
    if (w == command) return true;
  return false;
}

// Every command a row names is one the tool has (a misspelt one would drop the option silently).
void check_rows() {
  for (const Row& r : kRows)
    for (const std::string& w : split_list(r.commands)) {
      bool known = false;
      for (const Command& c : commands()) known |= w == c.name;
      COMAC_CHECK(known, "comac: the option table names no command '", w, "' (option --", r.name, ")");
    }
}

}  // namespace

Args command_args(const std::string& command, const std::string& summary) {
  static const bool checked = (check_rows(), true);
  (void)checked;
  Args args(command, summary);
  for (const Row& r : kRows) {
    if (!takes(r, command)) continue;
    switch (r.kind) {
      case Kind::Value: args.option(r.name, r.value, r.help); break;
      case Kind::Flag: args.flag(r.name, r.help); break;
      case Kind::List: args.list(r.name, r.help); break;
      case Kind::Threads: args.threads(); break;
    }
  }
  return args;
}

}  // namespace comac::cli
