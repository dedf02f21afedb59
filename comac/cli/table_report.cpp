#include "comac/cli/table_report.h"

#include <algorithm>
#include <cstdio>
#include <map>

#include "comac/data/io/png.h"
#include "comac/eval/cost_gain.h"
#include "comac/eval/plot.h"
#include "comac/eval/results_table.h"
#include "comac/version.h"
#include "tensor/file_io.h"

namespace comac::cli {

namespace {

// The rows of the plan in order of first appearance, each with its runs (one per seed).
struct Cell {
  const PlannedRun* run;
  std::vector<size_t> runs;
};

std::vector<Cell> cells_of(const Plan& plan) {
  std::vector<Cell> cells;
  std::map<std::string, size_t> at;
  for (size_t i = 0; i < plan.runs.size(); ++i) {
    auto [it, fresh] = at.emplace(plan.runs[i].cell(), cells.size());
    if (fresh) cells.push_back({&plan.runs[i], {}});
    cells[it->second].runs.push_back(i);
  }
  return cells;
}

// The mean of a row's collected runs; false when none was collected.
bool row_of(const Cell& cell, const Collection& c, const std::string& label, eval::TableRow& row) {
  std::vector<eval::TableRow> runs;
  for (size_t i : cell.runs) {
    if (c.docs[i].is_null()) continue;
    eval::TableRow r = eval::row_from_run_json(c.docs[i].at("results")[0], label, cell.run->type);
    if (cell.run->reverse) {  // place the reversed run's values in the forward columns
      std::reverse(r.sequences.begin(), r.sequences.end());
      std::reverse(r.miou.begin(), r.miou.end());
    }
    runs.push_back(r);
  }
  if (runs.empty()) return false;
  row = eval::mean_row(runs);
  if (runs.size() < cell.runs.size())
    row.label += " (" + std::to_string(runs.size()) + " of " + std::to_string(cell.runs.size()) + " runs)";
  return true;
}

std::string joined(const std::vector<std::string>& xs, const std::string& sep) {
  std::string s;
  for (const std::string& x : xs) s += (s.empty() ? "" : sep) + x;
  return s;
}

// A list in the README: the first few items and how many more.
std::string bullets(const std::vector<std::string>& items) {
  std::string s;
  const size_t shown = std::min<size_t>(items.size(), 20);
  for (size_t i = 0; i < shown; ++i) s += "- `" + items[i] + "`\n";
  if (shown < items.size()) s += "- and " + std::to_string(items.size() - shown) + " more (results.json)\n";
  return s + "\n";
}

json::Value strings_json(const std::vector<std::string>& xs) {
  json::Value a = json::Value::array();
  for (const std::string& x : xs) a.push_back(x);
  return a;
}

void write_plot(const std::string& out, const std::string& bench, const std::vector<eval::TableRow>& rows) {
  eval::LineChart c;
  c.title = "xM mIoU over time, " + bench;
  for (size_t i = 0; i < rows.size(); ++i) {
    if (rows[i].label.find(" rev") != std::string::npos) continue;
    c.series.push_back({rows[i].label, rows[i].curve, eval::series_colour(c.series.size())});
  }
  const int64_t per = rows.front().curve.size() / std::max<size_t>(1, rows.front().sequences.size());
  for (size_t s = 0; s < rows.front().sequences.size(); ++s)
    c.marks.push_back({static_cast<int64_t>(s) * per, rows.front().sequences[s]});
  c.smooth = std::max<int>(3, static_cast<int>(rows.front().curve.size() / 60));
  data::write_png_rgb8(out + "/" + bench + "_miou.png", eval::render_line_chart(c));
}
// Gain over Source against ms/frame, one disc per forward row (size: peak MB), the Pareto
// front joined; <bench>_cost_gain.png and the CSV behind it. False when there is no Source row.
// With a cost bench the x axis is its ms/frame per method, the discs still the runs' peak MB.
bool write_cost_gain(const std::string& out, const std::string& bench, const std::vector<eval::TableRow>& rows,
                     const std::vector<const PlannedRun*>& runs, const std::string& host, const CostBench* cost) {
  std::vector<eval::TableRow> fwd;
  size_t source = rows.size();
  for (size_t i = 0; i < rows.size(); ++i) {
    if (runs[i]->reverse) continue;
    if (runs[i]->method == "source" && source == rows.size()) source = fwd.size();
    fwd.push_back(rows[i]);
    if (cost) fwd.back().ms_per_frame = cost_bench_ms(*cost, runs[i]->method);
  }
  if (source == rows.size()) return false;
  const std::vector<eval::CostGainPoint> pts = eval::cost_gain_points(fwd, source);
  const std::vector<bool> front = eval::pareto_front(pts);
  comac::write_file_atomic(out + "/" + bench + "_cost_gain.csv", eval::cost_gain_csv(pts, front));
  eval::ScatterChart c;
  c.title = bench + ": gain over source vs cost";
  c.subtitle = "ms/frame: " + (cost ? cost->host : host) + "; reversed rows left out";
  c.x_label = "ms/frame";
  c.y_label = "xM avg mIoU gain over source (points)";
  c.size_label = "peak MB";
  const data::Rgb8 paper = eval::series_colour(2), ours = eval::series_colour(4);
  double top = 0;
  for (const eval::CostGainPoint& p : pts) top = std::max(top, p.gain);
  c.y_floor = -std::max(1.0, 1.5 * top);  // a collapsed method (LAME) would flatten the rest
  for (size_t i = 0; i < pts.size(); ++i) {
    c.points.push_back({pts[i].label, pts[i].ms_per_frame, pts[i].gain, pts[i].peak_mb,
                        pts[i].beyond_paper ? ours : paper});
    if (front[i]) c.front.push_back(i);
  }
  c.legend = {{paper, "in the paper table 1"}, {ours, "beyond the paper"}};
  data::write_png_rgb8(out + "/" + bench + "_cost_gain.png", eval::render_scatter(c));
  return true;
}

// "<SIMD> ISA, N thread(s) per run" from the runs' build records (every value seen, joined).
std::string host_label(const Collection& col) {
  std::vector<std::string> isa, threads;
  auto add = [](std::vector<std::string>& xs, const std::string& x) {
    if (std::find(xs.begin(), xs.end(), x) == xs.end()) xs.push_back(x);
  };
  for (const json::Value& d : col.docs) {
    if (d.is_null()) continue;
    if (d.has("build") && d.at("build").has("simd")) add(isa, d.at("build").at("simd").as_string("build simd"));
    if (d.has("threads")) add(threads, std::to_string(d.at("threads").as_int("threads")));
  }
  return (isa.empty() ? std::string("unknown") : joined(isa, "/")) + " isa, " +
         (threads.empty() ? std::string("?") : joined(threads, "/")) + " thread(s) per run";
}
}  // namespace

void write_table_report(const Plan& plan, const Collection& col, const ReportContext& ctx) {
  const PlanRequest& q = plan.request;
  const std::vector<Cell> cells = cells_of(plan);
  std::vector<std::string> threads, missing;
  for (const json::Value& d : col.docs)
    if (!d.is_null() && d.has("threads")) {
      const std::string t = std::to_string(d.at("threads").as_int("threads"));
      if (std::find(threads.begin(), threads.end(), t) == threads.end()) threads.push_back(t);
    }
  for (size_t i : col.missing) missing.push_back("line " + std::to_string(i + 1) + ": " + plan.runs[i].key());

  json::Value all = json::Value::object();
  all["command_line"] = ctx.command_line;
  all["commit"] = plan.runs.empty() ? std::string("unknown") : plan.runs.front().commit;
  all["build"] = build_json();
  all["preset"] = ctx.preset;
  json::Value runs = json::Value::object();
  runs["planned"] = static_cast<int64_t>(plan.runs.size());
  runs["counted"] = static_cast<int64_t>(plan.runs.size() - col.missing.size());
  runs["folders"] = strings_json(ctx.folders);
  if (q.seeds.size() > 1) {
    json::Value s = json::Value::array();
    for (int64_t x : q.seeds) s.push_back(x);
    runs["seeds"] = s;
    runs["seed_of"] = q.seed_of;
  }
  if (!missing.empty()) runs["missing"] = strings_json(missing);
  if (ctx.allow_mixed) runs["allow_mixed"] = true;
  if (!col.mixed.empty()) runs["mixed"] = strings_json(col.mixed);
  if (!col.duplicates.empty()) runs["duplicates"] = strings_json(col.duplicates);
  all["runs"] = runs;

  std::string md = "# comac results: preset " + ctx.preset_name + "\n\nCommand: `" + ctx.command_line +
                   "`  \nCommit: `" + all.at("commit").as_string() + "`  \nThreads per run: " +
                   (threads.empty() ? std::string("none ran") : joined(threads, ", ")) + "\n\n";
  if (q.seeds.size() > 1) {
    std::vector<std::string> s;
    for (int64_t x : q.seeds) s.push_back(std::to_string(x));
    const std::string what = q.seed_of == "method" ? "the methods' random draws"
                             : q.seed_of == "stream" ? "the simulated scenes" : "the methods' draws and the scenes";
    md += "Seeds " + joined(s, ", ") + " (" + what + "): each cell is the mean ± standard deviation (n - 1) of " +
          std::to_string(q.seeds.size()) + " runs; bold marks a column's best mean only where it beats every "
          "other row by more than the two standard deviations added.\n\n";
  }
  if (q.realtime_hz > 0)
    md += std::string("Every run under the sensor-rate protocol at ") + realtime_label(q.realtime_hz, false) +
          " Hz" + (q.async ? ", in the asynchronous two-core mode" : "") +
          " (comac adapt --realtime): a frame is scored with the labels it got on arrival; each result's "
          "`realtime` block holds the frames adapted on and the latency.\n\n";
  if (!missing.empty())
    md += "**Incomplete**: " + std::to_string(missing.size()) + " of " + std::to_string(plan.runs.size()) +
          " planned runs have no result (line of the plan: run):\n\n" + bullets(missing);
  if (ctx.allow_mixed && !col.mixed.empty())
    md += "**Mixed results** (--allow-mixed): these differ from the plan and are counted anyway:\n\n" +
          bullets(col.mixed);
  md += "xM mIoU (%) per sequence, one pass (I-Test); rev rows ran the sequences last to first and are shown in the "
        "forward columns.\n\n";

  for (const std::string& b : q.benches) {
    for (bool abl : {false, true}) {
      std::vector<eval::TableRow> rows;
      std::vector<const PlannedRun*> row_runs;
      for (const Cell& cl : cells) {
        const PlannedRun& r = *cl.run;
        if (r.bench != b || r.ablation != abl || r.reference) continue;
        eval::TableRow row;
        if (!row_of(cl, col, r.display, row)) continue;
        // The paper's rows: its methods at the preset's settings or one of its ablations.
        row.beyond_paper = !eval::paper_method(r.method) || !q.set.empty();
        rows.push_back(row);
        row_runs.push_back(&r);
      }
      if (rows.empty()) continue;
      if (abl)  // the default CoMAC row first, for reference
        for (const Cell& cl : cells)
          if (cl.run->bench == b && cl.run->label == "comac" && !cl.run->reverse) {
            eval::TableRow row;
            if (row_of(cl, col, "CoMAC", row)) {
              row.beyond_paper = !q.set.empty();
              rows.insert(rows.begin(), row);
            }
          }
      const std::string stem = b + (abl ? "_ablations" : "");
      const std::string caption = std::string("## ") + (abl ? "Ablations and sensitivity, " : "Table 1, ") + b;
      const std::string table = eval::table_markdown(rows, caption);
      md += table + "\n";
      std::printf("\n%s", table.c_str());
      comac::write_file_atomic(ctx.out + "/" + stem + ".csv", eval::table_csv(rows));
      all[stem] = eval::table_json(rows);
      if (!abl) {  // mIoU over time of every forward row
        write_plot(ctx.out, b, rows);
        md += "![mIoU over time, " + b + "](" + b + "_miou.png)\n\n";
        if (write_cost_gain(ctx.out, b, rows, row_runs, host_label(col), ctx.cost))
          md += "![gain over Source against cost, " + b + "](" + b + "_cost_gain.png) (points: " + b +
                "_cost_gain.csv; reversed rows left out; ms/frame " +
                (ctx.cost ? "from " + ctx.cost->host + ", not the runs' own" : "the runs' own wall clock") +
                ")\n\n";
      }
    }
  }
  comac::write_file_atomic(ctx.out + "/README.md", md);
  json::write_file(ctx.out + "/results.json", all);
}

}  // namespace comac::cli
