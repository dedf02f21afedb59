// Shared by the subcommands that adapt (adapt, demo, table): loading the checkpoint and
// preset, building the target stream, reading earlier runs' profiles, writing the results.
#pragma once
#include <string>
#include <vector>

#include "comac/cli/progress.h"
#include "comac/data/stream.h"
#include "comac/eval/results_table.h"
#include "comac/methods/runner.h"
#include "comac/models/adapt_settings.h"
#include "comac/models/source_model.h"

namespace comac::cli {

// The command as typed (for results files): prefix + the words.
std::string command_line(int argc, char** argv, const std::string& prefix);
// Where source models live: the ones the repository ships in checkpoints/<preset>/ (committed),
// the ones a run pre-trains in its run folder, runs/<preset>/ by default (ignored by git, as
// is everything under runs/).
std::string committed_checkpoint(const std::string& preset_name);  // checkpoints/<name>/source.ckpt
std::string default_run_folder(const std::string& preset_name);    // runs/<name>
// The committed checkpoint when there is one, else the run folder's (pre-trained there).
std::string default_source_checkpoint(const std::string& preset_name);
using models::load_source_for_adapt;
// The target stream of a benchmark at the checkpoint preset's camera and frame count.
// stream_seed 1 keeps the benchmark's own scenes; another value draws every simulated
// sequence's scene afresh from (its seed, stream_seed), the parts of one trajectory alike.
data::Stream target_stream(const models::Preset& p, const std::string& bench, bool reverse, int64_t frames,
                           uint64_t stream_seed = 1);
// A cost profile for --realtime from a file: either {"method": {"predict_ms": .., "step_ms": ..}}
// or the results JSON of an earlier --realtime run (each result's measured costs).
json::Value read_cost_profile(const std::string& path);
// The schedules of an earlier --async run, from its results JSON: {"method": schedule}.
json::Value read_async_schedules(const std::string& path);
// Running a method with progress lines from the run options: run_args.h.
// The diagnostics of one run as two charts beside its mIoU: the accuracy of each analysis label
// set (path_accuracy) and the queues' pseudo-source share and age (path_queues).
void write_diagnostics_plots(const std::string& path_accuracy, const std::string& path_queues,
                             const methods::RunResult& r);
// The drift guard's signals of one run (agreement EMA, confidence, the frame's xM mIoU, all in
// %), its resets marked "R" (beyond the paper).
void write_drift_plot(const std::string& path, const methods::RunResult& r);
// The mIoU-over-time chart of several runs (xM, per frame, smoothed), sequence starts marked.
void write_miou_plot(const std::string& path, const std::vector<methods::RunResult>& rows, const std::string& title);
// The paper's Table 1 rows of finished runs, labelled by method: adapt and demo print and
// write them with the writer `comac table` uses (eval/results_table).
std::vector<eval::TableRow> table_rows(const std::vector<methods::RunResult>& rows, const data::ClassSet& classes);
// Writes <dir>/<stem>.json, .csv and .md for a set of results.
void write_results(const std::string& dir, const std::string& stem, const std::vector<methods::RunResult>& rows,
                   const data::ClassSet& classes, const json::Value& meta);

}  // namespace comac::cli
