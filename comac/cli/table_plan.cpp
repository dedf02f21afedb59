#include "comac/cli/table_plan.h"

#include <cstdio>

#include <algorithm>
#include <cctype>
#include <cstdlib>

#include "comac/cli/adapt_common.h"
#include "comac/cli/args.h"
#include "comac/eval/results_table.h"
#include "comac/util/sha256.h"
#include "comac/version.h"
#include "tensor/error.h"

namespace comac::cli {

namespace {

std::string display_name(const std::string& m) {
  static const std::pair<const char*, const char*> names[] = {
      {"source", "Source"}, {"pslabel", "Pslabel"}, {"tent", "TENT"},         {"lame", "LAME"},
      {"xmuda_pl", "xMUDA-pl"}, {"mmtta", "MMTTA"}, {"mmtta_rs", "MMTTA-rs"}, {"cotta", "CoTTA"},
      {"eata", "EATA"},     {"eta", "ETA"},         {"comac", "CoMAC"},
      {"latte", "Latte"}};
  for (auto& [k, v] : names)
    if (m == k) return v;
  return m;
}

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

PlannedRun cell(const std::string& bench, const std::string& method, const std::string& label,
                const std::string& display, const std::string& type, const std::string& set, bool reverse,
                bool ablation) {
  PlannedRun r;
  r.bench = bench, r.method = method, r.label = label, r.display = display, r.type = type, r.set = set;
  r.reverse = reverse, r.ablation = ablation;
  return r;
}

// The value at a dotted path of a document (null when any part is absent).
json::Value at_path(const json::Value& doc, const std::string& path) {
  const json::Value* v = &doc;
  size_t p = 0;
  while (true) {
    const size_t dot = path.find('.', p);
    const std::string part = path.substr(p, dot == std::string::npos ? std::string::npos : dot - p);
    if (!v->is_object() || !v->has(part)) return json::Value();
    v = &v->at(part);
    if (dot == std::string::npos) return *v;
    p = dot + 1;
  }
}

}  // namespace

std::string PlannedRun::cell() const { return bench + (reverse ? "-rev" : "") + "_" + label; }

std::string PlannedRun::key() const { return identity_key(identity()); }
std::string PlannedRun::hash() const { return sha256_hex(identity().dump(-1)).substr(0, 16); }
std::string PlannedRun::stem() const { return key() + "_" + hash(); }

std::vector<std::string> PlannedRun::adapt_args(const std::string& runs_dir) const {
  std::vector<std::string> a = {"adapt",  "--method",        method,  "--bench", bench,
                                "--ckpt", checkpoint,        "--frames", std::to_string(frames),
                                "--seed", std::to_string(seed), "--stream-seed", std::to_string(stream_seed),
                                "--label", label,            "--out",   runs_dir, "--name", stem(), "--skip-existing"};
  if (!set.empty()) a.insert(a.end(), {"--set", set});
  if (reverse) a.push_back("--reverse");
  if (!realtime.empty()) {
    a.insert(a.end(), {"--realtime", realtime.substr(0, realtime.find(' '))});
    if (realtime.find(" async") != std::string::npos) a.push_back("--async");
  }
  return a;
}

json::Value result_identity(const json::Value& doc) {
  if (!doc.is_object() || !doc.has("command") || !doc.at("command").is_string() ||
      doc.at("command").as_string() != "comac adapt" || !doc.has("label") || !doc.has("results") ||
      !doc.at("results").is_array() || doc.at("results").size() != 1)
    return json::Value();
  // The plan's entries where comac adapt writes them: the method in its result, the build's
  // under "build", the others at the top (RunIdentity::results_json); the protocol only if run.
  json::Value v = json::Value::object();
  for (const std::string& k : methods::RunIdentity::plan_fields())
    if (k == "method")
      v[k] = at_path(doc.at("results")[0], k);
    else if (k != "realtime" || doc.has(k))
      v[k] = at_path(doc, k);
  return v;
}

std::string identity_key(const json::Value& id) {
  const json::Value &bench = id.at("bench"), &rev = id.at("reverse"), &label = id.at("label"),
                    &seed = id.at("seed"), &stream = id.at("stream_seed");
  if (!bench.is_string() || !rev.is_bool() || !label.is_string() || !seed.is_number() || !stream.is_number())
    return "";
  return bench.as_string() + (rev.as_bool() ? "-rev" : "") + "_" + label.as_string() + "_seed" +
         std::to_string(static_cast<int64_t>(seed.as_number())) + "_stream" +
         std::to_string(static_cast<int64_t>(stream.as_number()));
}

std::vector<int64_t> parse_seeds(const std::string& list, const std::string& option) {
  std::vector<int64_t> seeds;
  for (const std::string& s : split_list(list)) {
    char* end = nullptr;
    const long long v = std::strtoll(s.c_str(), &end, 10);
    COMAC_CHECK(end && *end == '\0' && v >= 1, option, " '", list, "': '", s, "' is not a positive integer");
    for (int64_t x : seeds) COMAC_CHECK(x != v, option, " '", list, "': seed ", v, " twice");
    seeds.push_back(v);
  }
  COMAC_CHECK(!seeds.empty(), option, " '", list, "': no seed");
  return seeds;
}

Plan make_plan(const PlanRequest& q, const std::string& runs_dir) {
  COMAC_CHECK(q.seed_of == "method" || q.seed_of == "stream" || q.seed_of == "both", "--seed-of '", q.seed_of,
              "': expected method, stream or both");
  COMAC_CHECK(!q.seeds.empty(), "comac table: no seeds");
  std::vector<PlannedRun> cells;
  for (const std::string& b : q.benches) {
    if (q.main_rows)
      for (const std::string& m : q.methods) {
        cells.push_back(cell(b, m, m, display_name(m), eval::method_type(m), q.set, false, false));
        // The paper's reversed rows, and Latte's and CoMAC-static's (beyond the paper: Latte is
        // its successor, comac-static CoMAC without learning; same protocol). The bn tier has
        // none: each frame is its own, so its reversed row is its forward one by construction.
        if (q.reversed_rows &&
            (m == "tent" || m == "mmtta_rs" || m == "comac" || m == "latte" || m == "comac-static"))
          cells.push_back(cell(b, m, m, display_name(m) + " rev", eval::method_type(m), q.set, true, false));
      }
    if (q.ablations && b == "s2s") {
      const bool has_comac = q.main_rows && std::find(q.methods.begin(), q.methods.end(), "comac") != q.methods.end();
      if (!has_comac) {  // the ablation table's first row
        cells.push_back(cell(b, "comac", "comac", "CoMAC", eval::method_type("comac"), q.set, false, false));
        cells.back().reference = true;
      }
      for (auto& [name, set] : ablations())
        cells.push_back(cell(b, "comac", "comac-" + file_safe(name), "CoMAC " + name, "MM-CTTA",
                             q.set.empty() ? set : q.set + "," + set, false, true));
    }
  }
  Plan plan;
  plan.request = q;
  plan.runs_dir = runs_dir;
  const json::Value build = build_json();
  const std::string commit = std::string(build_commit());
  std::map<std::string, std::string> sha;
  for (const std::string& b : q.benches) {
    COMAC_CHECK(q.checkpoints.count(b), "comac table: no source checkpoint for ", b);
    sha[b] = sha256_file(q.checkpoints.at(b), "source checkpoint");
  }
  // Seed after seed: the first seed's table is complete before the next seed starts.
  for (int64_t s : q.seeds)
    for (PlannedRun r : cells) {
      r.frames = q.frames;
      r.realtime = realtime_label(q.realtime_hz, q.async);
      r.seed = q.seed_of == "stream" ? 1 : s;
      r.stream_seed = q.seed_of == "method" ? 1 : s;
      r.checkpoint = q.checkpoints.at(r.bench);
      r.checkpoint_sha256 = sha[r.bench];
      r.commit = commit;
      r.arch = build.at("arch").as_string();
      r.simd = build.at("simd").as_string();
      r.embree_isa = build.at("embree_isa").as_string();
      plan.runs.push_back(r);
    }
  return plan;
}

std::string shell_words(const std::vector<std::string>& words) {
  std::string s;
  for (const std::string& w : words) {
    bool plain = !w.empty();
    for (char c : w)
      plain = plain && (std::isalnum(static_cast<unsigned char>(c)) || std::string("_-./=,:+@%").find(c) != std::string::npos);
    if (!s.empty()) s += ' ';
    if (plain) {
      s += w;
      continue;
    }
    s += '\'';
    for (char c : w) s += c == '\'' ? std::string("'\\''") : std::string(1, c);
    s += '\'';
  }
  return s;
}

std::string plan_text(const Plan& plan, const std::string& comac) {
  // The program goes in as written (it may be a path, a variable or a wrapper); the rest quoted.
  std::string t;
  for (const PlannedRun& r : plan.runs) t += comac + " " + shell_words(r.adapt_args(plan.runs_dir)) + "\n";
  return t;
}

std::string slurm_script(const Plan& plan, const std::string& plan_path, const std::string& job_name) {
  COMAC_CHECK(!plan.runs.empty(), "comac table --slurm: the plan has no runs");
  const std::string threads = std::to_string(plan.task_threads);
  std::string s = "#!/bin/bash\n";
  s += "# comac table as a Slurm array job: task i runs line i + 1 of " + plan_path + " (" +
       std::to_string(plan.runs.size()) + " runs).\n# Submit it from the folder it was written in: sbatch " +
       "<this file>. Then: comac table ... --collect " + plan.runs_dir + "\n";
  s += "#SBATCH --job-name=" + job_name + "\n";
  s += "#SBATCH --array=0-" + std::to_string(plan.runs.size() - 1) + "\n";
  s += "#SBATCH --ntasks=1\n";
  s += "#SBATCH --cpus-per-task=" + threads + "\n";
  s += "#SBATCH --mem=" + std::to_string(plan.task_memory_mb) + "M\n";
  s += "#SBATCH --output=" + plan.runs_dir + "/slurm-%A_%a.log\n";
  s += "set -euo pipefail\n";
  s += "cd \"${SLURM_SUBMIT_DIR:-.}\"\n";
  s += "plan=" + shell_words({plan_path}) + "\n";
  s += "line=$(sed -n \"$((SLURM_ARRAY_TASK_ID + 1))p\" \"$plan\")\n";
  s += "if [ -z \"$line\" ]; then echo \"no line $((SLURM_ARRAY_TASK_ID + 1)) in $plan\" >&2; exit 1; fi\n";
  s += "export COMAC_THREADS=\"${SLURM_CPUS_PER_TASK:-" + threads + "}\"\n";
  s += "eval \"$line\"\n";
  return s;
}

}  // namespace comac::cli
