// comac table: the paper's Table 1 (and, with --ablations, its Fig. 3 / Table 3 variants)
// at a preset: every method over each benchmark, forward and (for the paper's rev rows)
// reversed, each run an independent job (--jobs N at once, pinned), each result kept as a
// file so that an interrupted table resumes where it stopped.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <unistd.h>
#include <cstdio>
#include <filesystem>

#include "comac/version.h"
#include "comac/cli/adapt_common.h"
#include "comac/cli/args.h"
#include "comac/cli/job_pool.h"
#include "comac/eval/plot.h"
#include "comac/eval/results_table.h"
#include "comac/methods/method.h"
#include "comac/train/pretrain.h"
#include "tensor/threads.h"

namespace comac::cli {

namespace {
namespace fs = std::filesystem;

std::string display_name(const std::string& m) {
  static const std::pair<const char*, const char*> names[] = {
      {"source", "Source"}, {"pslabel", "Pslabel"}, {"tent", "TENT"},         {"lame", "LAME"},
      {"xmuda_pl", "xMUDA-pl"}, {"mmtta", "MMTTA"}, {"mmtta_rs", "MMTTA-rs"}, {"cotta", "CoTTA"},
      {"eata", "EATA"},     {"eta", "ETA"},         {"comac", "CoMAC"}};
  for (auto& [k, v] : names)
    if (m == k) return v;
  return m;
}

struct Run {
  std::string bench, method, label, display, type, set;
  bool reverse = false;
  std::string stem() const { return bench + (reverse ? "-rev" : "") + "_" + label; }
};

// The ablation variants of the paper's Fig. 3 and Table 3 (S-to-S), as CoMAC settings.
std::vector<std::pair<std::string, std::string>> ablations() {
  return {{"raw-only", "comac.raw_only=true"},      {"aug-only", "comac.aug_only=true"},
          {"w/o iMPA", "comac.no_impa=true"},       {"w/o xMPF", "comac.no_xmpf=true"},
          {"w/o Update", "comac.no_update=true"},   {"w/o Restore", "comac.no_restore=true"},
          {"p_rs 0.3", "comac.p_rs=0.3"},           {"p_rs 0.7", "comac.p_rs=0.7"},
          {"p_rs 1.0", "comac.p_rs=1.0"},           {"tau_cf 0.0", "comac.tau_cf=0.0"},
          {"tau_cf 0.5", "comac.tau_cf=0.5"},       {"tau_cf 0.9", "comac.tau_cf=0.9"},
          {"lambda_cts 0", "comac.lambda_cts=0"},   {"lambda_cts 0.01", "comac.lambda_cts=0.01"},
          {"lambda_cts 0.1", "comac.lambda_cts=0.1"}};
}

std::string file_safe(std::string s) {
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '-' && c != '_') c = '_';
  return s;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  size_t p = 0;
  while (p <= s.size()) {
    size_t e = s.find(',', p);
    if (e == std::string::npos) e = s.size();
    if (e > p) out.push_back(s.substr(p, e - p));
    p = e + 1;
  }
  return out;
}
}  // namespace

int cmd_table(int argc, char** argv) {
  Args args("table", "every method over s2s and s2w (forward and reversed): the paper's Table 1 layout");
  args.option("preset", "embedded", "preset of the source models")
      .option("bench", "s2s,s2w", "benchmarks")
      .option("methods", "all", "methods (comma separated) or all")
      .option("ckpt-s2s", "", "source checkpoint for s2s (default: runs/<preset>/source.ckpt, pre-trained if absent)")
      .option("ckpt-s2w", "", "source checkpoint for s2w (default: runs/<preset>-s2w/source.ckpt)")
      .option("frames", "0", "frames per sequence (0: the preset's)")
      .option("set", "", "settings overrides for every run, e.g. tent.lr=1e-4")
      .option("jobs", "1", "runs at once, each pinned to its own CPUs")
      .option("threads", "", "threads per run (default: cores / jobs)")
      .option("out", "", "results folder (default: results/<preset>)")
      .flag("no-rev", "skip the reversed rows (TENT, MMTTA-rs and CoMAC rev in the paper)")
      .flag("ablations", "add the ablation and sensitivity variants of CoMAC (Fig. 3, Table 3) on s2s")
      .flag("only-ablations", "only the ablation table");
  if (!args.parse(argc, argv)) return 0;
  const models::Preset base = models::load_preset(args.get("preset"));
  const std::string out = args.get("out").empty() ? "results/" + base.name : args.get("out");
  const std::string parts = out + "/runs";
  fs::create_directories(parts);
  const int jobs = static_cast<int>(args.get_int("jobs"));
  const int cores = static_cast<int>(std::max<long>(1, ::sysconf(_SC_NPROCESSORS_ONLN)));
  const int threads = args.has("threads") ? static_cast<int>(args.get_int("threads")) : std::max(1, cores / jobs);
  std::vector<std::string> methods = args.get("methods") == "all" ? methods::method_names() : split(args.get("methods"));
  const std::vector<std::string> benches = split(args.get("bench"));

  // 1. Source checkpoints, one per benchmark (each its own class set).
  std::map<std::string, std::string> ckpt;
  for (const std::string& b : benches) {
    models::Preset p = base;
    if (b != p.classes) {
      p.classes = b;
      p.name += "-" + b;
    }
    std::string path = args.get("ckpt-" + b);
    if (path.empty()) path = "runs/" + p.name + "/source.ckpt";
    if (!fs::exists(path)) {
      std::printf("table: no source model for %s at %s; pre-training one\n", b.c_str(), path.c_str());
      train::PretrainOptions po;
      po.out_dir = fs::path(path).parent_path().string();
      train::pretrain(p, po);
    }
    ckpt[b] = path;
  }

  // 2. The runs.
  std::vector<Run> runs;
  const bool only_abl = args.flag_set("only-ablations");
  for (const std::string& b : benches) {
    if (!only_abl)
      for (const std::string& m : methods) {
        runs.push_back({b, m, m, display_name(m), eval::method_type(m), args.get("set"), false});
        if (!args.flag_set("no-rev") && (m == "tent" || m == "mmtta_rs" || m == "comac"))
          runs.push_back({b, m, m, display_name(m) + " rev", eval::method_type(m), args.get("set"), true});
      }
    if ((args.flag_set("ablations") || only_abl) && b == "s2s")
      for (auto& [name, set] : ablations()) {
        const std::string s = args.get("set").empty() ? set : args.get("set") + "," + set;
        runs.push_back({b, "comac", "comac-" + file_safe(name), "CoMAC " + name, "MM-CTTA", s, false});
      }
  }
  std::vector<Job> todo;
  for (const Run& r : runs) {
    const std::string file = parts + "/" + r.stem() + ".json";
    if (fs::exists(file)) continue;  // finished before: kept
    Job j;
    j.label = r.display + " on " + r.bench;
    j.log = parts + "/" + r.stem() + ".log";
    j.args = {"adapt", "--method", r.method, "--bench", r.bench, "--ckpt", ckpt[r.bench], "--out", parts, "--name",
              r.stem(), "--frames", std::to_string(args.get_int("frames"))};
    if (!r.set.empty()) j.args.insert(j.args.end(), {"--set", r.set});
    if (r.reverse) j.args.push_back("--reverse");
    todo.push_back(j);
  }
  std::printf("comac table: %zu runs (%zu kept from before), %d at once with %d threads each\n", runs.size(),
              runs.size() - todo.size(), jobs, threads);
  std::vector<int> codes = run_jobs(todo, jobs, threads);
  int failed = 0;
  for (size_t i = 0; i < codes.size(); ++i)
    if (codes[i] != 0) {
      std::fprintf(stderr, "table: %s failed (exit %d), see %s\n", todo[i].label.c_str(), codes[i], todo[i].log.c_str());
      failed++;
    }

  // 3. The tables, from the kept results.
  json::Value all = json::Value::object();
  all["command_line"] = command_line(argc, argv, "comac table");
  all["commit"] = git_commit();
  all["build"] = build_json();
  all["preset"] = models::preset_to_json(base);
  std::string md = "# comac results: preset " + base.name + "\n\nCommand: `" + all.at("command_line").as_string() +
                   "`  \nCommit: `" + all.at("commit").as_string() + "`  \nThreads per run: " +
                   std::to_string(threads) + "\n\nxM mIoU (%) per sequence, one pass (I-Test); rev rows ran the "
                   "sequences last to first and are shown in the forward columns.\n\n";
  for (const std::string& b : benches) {
    for (bool abl : {false, true}) {
      std::vector<eval::TableRow> rows;
      for (const Run& r : runs) {
        const bool is_abl = r.label.rfind("comac-", 0) == 0;
        if (r.bench != b || is_abl != abl) continue;
        const std::string file = parts + "/" + r.stem() + ".json";
        if (!fs::exists(file)) continue;
        json::Value doc = json::parse_file(file);
        eval::TableRow row = eval::row_from_run_json(doc.at("results")[0], r.display, r.type);
        if (r.reverse) {  // place the reversed run's values in the forward columns
          std::reverse(row.sequences.begin(), row.sequences.end());
          std::reverse(row.miou.begin(), row.miou.end());
        }
        rows.push_back(row);
      }
      if (rows.empty()) continue;
      if (abl) {  // the default CoMAC row first, for reference
        for (const Run& r : runs)
          if (r.bench == b && r.method == "comac" && r.label == "comac" && !r.reverse &&
              fs::exists(parts + "/" + r.stem() + ".json"))
            rows.insert(rows.begin(), eval::row_from_run_json(json::parse_file(parts + "/" + r.stem() + ".json")
                                                                  .at("results")[0], "CoMAC", "MM-CTTA"));
      }
      const std::string stem = b + (abl ? "_ablations" : "");
      const std::string caption = std::string("## ") + (abl ? "Ablations and sensitivity, " : "Table 1, ") + b;
      const std::string table = eval::table_markdown(rows, caption);
      md += table + "\n";
      std::printf("\n%s", table.c_str());
      ag::write_file_atomic(out + "/" + stem + ".csv", eval::table_csv(rows));
      all[stem] = eval::table_json(rows);
      if (!abl) {  // mIoU over time of every forward row
        eval::LineChart c;
        c.title = "xM mIoU over time, " + b;
        for (size_t i = 0; i < rows.size(); ++i) {
          if (rows[i].label.find(" rev") != std::string::npos) continue;
          c.series.push_back({rows[i].label, rows[i].curve, eval::series_colour(c.series.size())});
        }
        const int64_t per = rows.front().curve.size() / std::max<size_t>(1, rows.front().sequences.size());
        for (size_t s = 0; s < rows.front().sequences.size(); ++s)
          c.marks.push_back({static_cast<int64_t>(s) * per, rows.front().sequences[s]});
        c.smooth = std::max<int>(3, static_cast<int>(rows.front().curve.size() / 60));
        data::write_png_rgb8(out + "/" + b + "_miou.png", eval::render_line_chart(c));
        md += "![mIoU over time, " + b + "](" + b + "_miou.png)\n\n";
      }
    }
  }
  ag::write_file_atomic(out + "/README.md", md);
  json::write_file(out + "/results.json", all);
  std::printf("\nwrote %s/README.md, results.json, per-benchmark CSV and plots (runs in %s)\n", out.c_str(),
              parts.c_str());
  return failed ? 1 : 0;
}

}  // namespace comac::cli
