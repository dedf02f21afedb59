// comac table: the paper's Table 1 (and, with --ablations, its Fig. 3 / Table 3 variants)
// at a preset: every method over each benchmark, forward and (for the paper's rev rows)
// reversed, once per seed. The runs are a plan (table_plan.h), one comac adapt command each
// with its own results file; they run here (--jobs N, pinned), or elsewhere from the plan
// file (--plan: GNU parallel, --slurm: a Slurm array), and the table is built from whatever
// results are collected (table_collect.h), so an interrupted table resumes where it stopped.
#include <optional>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>

#include "comac/cli/adapt_common.h"
#include "comac/cli/args.h"
#include "comac/cli/cost_bench.h"
#include "comac/cli/options.h"
#include "comac/cli/job_pool.h"
#include "comac/cli/run_args.h"
#include "comac/cli/table_collect.h"
#include "comac/cli/table_plan.h"
#include "comac/cli/table_report.h"
#include "comac/methods/method.h"
#include "comac/train/pretrain.h"
#include "tensor/file_io.h"

namespace comac::cli {

namespace {
namespace fs = std::filesystem;

// Runs the planned runs that have no results file yet, `jobs` at a time; returns how many failed.
int run_locally(const Plan& plan, int jobs, int threads) {
  std::vector<Job> todo;
  for (const PlannedRun& r : plan.runs) {
    if (fs::exists(plan.runs_dir + "/" + r.stem() + ".json")) continue;  // finished before: kept
    Job j;
    j.label = r.display + " on " + r.bench + (plan.request.seeds.size() > 1 ? " seed " + std::to_string(
                                                  plan.request.seed_of == "stream" ? r.stream_seed : r.seed) : "");
    j.log = plan.runs_dir + "/" + r.stem() + ".log";
    j.args = r.adapt_args(plan.runs_dir);
    todo.push_back(j);
  }
  std::printf("comac table: %zu runs (%zu kept from before), %d at once with %d threads each\n", plan.runs.size(),
              plan.runs.size() - todo.size(), jobs, threads);
  const std::vector<int> codes = run_jobs(todo, jobs, threads);
  int failed = 0;
  for (size_t i = 0; i < codes.size(); ++i)
    if (codes[i] != 0) {
      std::fprintf(stderr, "table: %s failed (exit %d), see %s\n", todo[i].label.c_str(), codes[i], todo[i].log.c_str());
      failed++;
    }
  return failed;
}

// The plan's lines for the runs that have no result, for rerunning just those.
void write_missing(const Plan& plan, const Collection& c, const std::string& comac, const std::string& path) {
  if (c.missing.empty()) {
    fs::remove(path);
    return;
  }
  Plan rest = plan;
  rest.runs.clear();
  std::printf("\nmissing runs (%zu of %zu; their lines of the plan are in %s):\n", c.missing.size(), plan.runs.size(),
              path.c_str());
  for (size_t i : c.missing) {
    rest.runs.push_back(plan.runs[i]);
    std::printf("  line %zu: %s\n", i + 1, plan.runs[i].key().c_str());
  }
  comac::write_file_atomic(path, plan_text(rest, comac));
}

// --cost-bench read and checked against the plan before a run starts or a file is written: an
// entry for every forward method at the runs' thread count, and no --set (the benchmark times
// the preset's settings).
CostBench checked_cost_bench(const std::string& path, int threads, const Plan& plan) {
  COMAC_CHECK(plan.request.set.empty(), "comac table: --cost-bench times the methods at the preset's settings; "
              "with --set '", plan.request.set, "' its ms/frame would be another method's");
  CostBench cb = read_cost_bench(path, threads);
  for (const PlannedRun& r : plan.runs)
    if (!r.reverse && !r.ablation && !r.reference) (void)cost_bench_ms(cb, r.method);
  return cb;
}
// The one thread count the collected runs used (--cost-bench must match it).
int runs_threads(const Collection& c) {
  int threads = 0;
  for (const json::Value& d : c.docs) {
    if (d.is_null() || !d.has("threads")) continue;
    const int t = static_cast<int>(d.at("threads").as_int("threads"));
    COMAC_CHECK(threads == 0 || t == threads, "comac table --cost-bench: the collected runs used ", threads,
                " and ", t, " threads; the benchmark's figures are for one thread count");
    threads = t;
  }
  COMAC_CHECK(threads > 0, "comac table --cost-bench: no collected run records its thread count");
  return threads;
}

void print_notes(const char* what, const std::vector<std::string>& notes) {
  if (notes.empty()) return;
  std::printf("%s (%zu):\n", what, notes.size());
  for (size_t i = 0; i < notes.size() && i < 20; ++i) std::printf("  %s\n", notes[i].c_str());
  if (notes.size() > 20) std::printf("  and %zu more\n", notes.size() - 20);
}
}  // namespace

int cmd_table(int argc, char** argv) {
  Args args = command_args("table", "every method over s2s and s2w (forward and reversed): the paper's Table 1 layout");
  if (!args.parse(argc, argv)) return 0;
  const bool collect = args.has("collect"), write_plan = args.has("plan") || args.has("slurm");
  COMAC_CHECK(!(collect && write_plan), "comac table: --collect builds a table, --plan / --slurm write one to "
              "run; give one of them");
  const models::Preset base = models::load_preset(args.get("preset"));
  const std::string out = args.get("out").empty() ? "results/" + base.name : args.get("out");
  const std::string parts = out + "/runs";
  fs::create_directories(parts);

  // 1. Source checkpoints, one per benchmark (each its own class set).
  PlanRequest req;
  req.benches = split_list(args.get("bench"));
  req.methods = args.get("methods") == "all" ? methods::method_names() : split_list(args.get("methods"));
  for (const std::string& b : req.benches) {
    const models::Preset p = models::preset_for_classes(base, b);
    std::string path = args.get("ckpt-" + b);
    if (path.empty()) path = default_source_checkpoint(p.name);
    if (!fs::exists(path)) {
      // --set checked before pre-training (the model's adapt settings are its preset's).
      std::vector<std::pair<std::string, std::string>> runs;
      for (const std::string& m : req.methods) runs.push_back({m, args.get("set")});
      check_run_settings(p.adapt, runs);
      COMAC_CHECK(!collect, "comac table --collect: no source model for ", b, " at ", path,
                  " (the results are checked against its content hash; give --ckpt-", b, ")");
      std::printf("table: no source model for %s at %s; pre-training one\n", b.c_str(), path.c_str());
      train::PretrainOptions po;
      po.out_dir = fs::path(path).parent_path().string();
      train::pretrain(p, po);
    }
    req.checkpoints[b] = path;
  }

  // 2. The plan.
  req.set = args.get("set");
  req.frames = args.get_int("frames");
  req.realtime_hz = args.get_double("realtime");
  req.async = args.flag_set("async");
  COMAC_CHECK(req.realtime_hz >= 0, "comac table: --realtime ", req.realtime_hz, ", expected a rate in Hz (0: off)");
  COMAC_CHECK(!req.async || req.realtime_hz > 0, "comac table: --async needs --realtime HZ");
  req.main_rows = !args.flag_set("only-ablations");
  req.reversed_rows = !args.flag_set("no-rev");
  req.ablations = args.flag_set("ablations") || args.flag_set("only-ablations");
  req.seeds = parse_seeds(args.get("seeds"), "--seeds");
  req.seed_of = args.get("seed-of");
  Plan plan = make_plan(req, parts);
  for (const std::string& b : req.benches) {  // every run's settings, before the first starts
    std::vector<std::pair<std::string, std::string>> runs;
    for (const PlannedRun& r : plan.runs)
      if (r.bench == b) runs.push_back({r.method, r.set});
    check_run_settings(load_source_for_adapt(req.checkpoints.at(b)).preset.adapt, runs);
  }
  plan.task_threads = base.task_threads;
  plan.task_memory_mb = base.task_memory_mb;
  if (write_plan) {
    std::string plan_path = args.get("plan");
    if (plan_path.empty()) {
      plan_path = args.get("slurm");
      if (plan_path.size() > 7 && plan_path.compare(plan_path.size() - 7, 7, ".sbatch") == 0) plan_path.resize(plan_path.size() - 7);
      plan_path += ".plan";
    }
    comac::write_file_atomic(plan_path, plan_text(plan, args.get("comac")));
    std::printf("comac table: wrote %zu runs to %s (results to %s/<run>_<hash>.json; GNU parallel: parallel -j N < %s)\n",
                plan.runs.size(), plan_path.c_str(), parts.c_str(), plan_path.c_str());
    if (args.has("slurm")) {
      comac::write_file_atomic(args.get("slurm"), slurm_script(plan, plan_path, "comac-table-" + base.name));
      std::printf("comac table: wrote the Slurm array job %s (%zu tasks, %lld cpus and %lld MB each): sbatch %s\n",
                  args.get("slurm").c_str(), plan.runs.size(), (long long)plan.task_threads,
                  (long long)plan.task_memory_mb, args.get("slurm").c_str());
    }
    std::printf("then: comac table <the same options> --collect %s [more folders]\n", parts.c_str());
    return 0;
  }

  // 3. The runs, here, unless collecting what ran elsewhere; --cost-bench checked first.
  std::optional<CostBench> cost;
  if (!collect) {
    const int jobs = static_cast<int>(args.get_int("jobs"));
    const int cores = static_cast<int>(std::max<long>(1, ::sysconf(_SC_NPROCESSORS_ONLN)));
    const int threads = args.has("threads") ? static_cast<int>(args.get_int("threads")) : std::max(1, cores / jobs);
    if (args.has("cost-bench")) cost = checked_cost_bench(args.get("cost-bench"), threads, plan);
    run_locally(plan, jobs, threads);
  }

  // 4. The table, from the results collected.
  const std::vector<std::string> folders = collect ? args.get_list("collect") : std::vector<std::string>{parts};
  const Collection c = collect_results(plan, folders, args.flag_set("allow-mixed"));
  print_notes("results of other commits, checkpoints, settings or builds, counted (--allow-mixed)", c.mixed);
  print_notes("the same run found again, counted once", c.duplicates);
  print_notes("results of runs this table does not plan, left out", c.unplanned);
  if (!c.others.empty())
    std::printf("%zu JSON files in those folders are not labelled comac adapt runs (written before comac table "
                "--plan, or of several methods), left out\n", c.others.size());
  ReportContext ctx;
  ctx.out = out;
  ctx.preset_name = base.name;
  ctx.preset = models::preset_to_json(base);
  ctx.command_line = command_line(argc, argv, "comac table");
  ctx.folders = folders;
  ctx.allow_mixed = args.flag_set("allow-mixed");
  if (collect && args.has("cost-bench")) cost = checked_cost_bench(args.get("cost-bench"), runs_threads(c), plan);
  if (cost) ctx.cost = &*cost;
  write_table_report(plan, c, ctx);
  write_missing(plan, c, args.get("comac"), out + "/missing.plan");
  std::printf("\nwrote %s/README.md, results.json, per-benchmark CSV and plots (%zu of %zu runs, from %s)\n",
              out.c_str(), plan.runs.size() - c.missing.size(), plan.runs.size(), folders.front().c_str());
  return c.missing.empty() ? 0 : 1;
}

}  // namespace comac::cli
