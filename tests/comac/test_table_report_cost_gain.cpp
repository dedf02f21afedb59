// comac table's report from hand-made results: the cost-gain CSV (gains over Source worked out
// by hand, the front, the beyond-the-paper flag) and picture beside the Table 1 Markdown that
// marks the rows beyond the paper; with --cost-bench, the picture's ms/frame read from a
// hand-written Google Benchmark JSON instead of the runs' own.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "comac/cli/cost_bench.h"
#include "comac/cli/table_report.h"
#include "tests/support/test_support.h"

namespace comac::cli {
namespace {

json::Value result(const PlannedRun& r, double avg, double ms, double mb) {
  json::Value d = json::Value::object();
  d["threads"] = int64_t{1};
  json::Value b = json::Value::object();
  b["simd"] = "testisa";
  d["build"] = b;
  json::Value seq = json::Value::object(), xm = json::Value::object(), av = json::Value::object();
  seq["name"] = "A";
  xm["miou"] = avg;
  seq["xm"] = xm;
  av["xm"] = avg;
  json::Value run = json::Value::object();
  run["method"] = r.method;
  run["sequences"] = json::Value::array();
  run["sequences"].push_back(seq);
  run["average_miou"] = av;
  run["ms_per_frame"] = ms;
  run["peak_rss_bytes"] = mb * 1048576.0;
  d["results"] = json::Value::array();
  d["results"].push_back(run);
  return d;
}

std::string read(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// Source, ETA and CoMAC on s2s, forward rows only, over a stand-in checkpoint in `dir`.
Plan three_row_plan(const std::string& dir) {
  std::ofstream(dir + "/source.ckpt") << "stand-in checkpoint";
  PlanRequest q;
  q.benches = {"s2s"};
  q.methods = {"source", "eta", "comac"};
  q.checkpoints["s2s"] = dir + "/source.ckpt";
  q.frames = 2;
  q.reversed_rows = false;
  return make_plan(q, dir + "/runs");
}

TEST(TableReportCostGain, CsvPictureAndMarkedRows) {
  const std::string dir = test::temp_dir("report-cost-gain");
  const Plan plan = three_row_plan(dir);
  ASSERT_EQ(plan.runs.size(), 3u);
  Collection c;
  c.files = {"a", "b", "c"};
  // Source 20 @ 30 ms; ETA +1.25 @ 50 ms; CoMAC +1.0 @ 140 ms (ETA cheaper and better: off the front).
  c.docs = {result(plan.runs[0], 20, 30, 55), result(plan.runs[1], 21.25, 50, 84), result(plan.runs[2], 21, 140, 100)};
  ReportContext ctx;
  ctx.out = dir;
  ctx.preset_name = "test";
  ctx.preset = json::Value::object();
  ctx.command_line = "comac table";
  write_table_report(plan, c, ctx);
  EXPECT_EQ(read(dir + "/s2s_cost_gain.csv"),
            "method,gain_miou,gain_std,ms_per_frame,peak_mb,pareto,beyond_paper\n"
            "Source,0.00,0.00,30.0,55.0,1,0\nETA,1.25,0.00,50.0,84.0,1,1\nCoMAC,1.00,0.00,140.0,100.0,0,0\n");
  EXPECT_GT(std::filesystem::file_size(dir + "/s2s_cost_gain.png"), 1000u);
  const std::string md = read(dir + "/README.md");
  EXPECT_NE(md.find("| ETA \u2020 | CTTA |"), std::string::npos) << md;
  EXPECT_NE(md.find("| CoMAC | MM-CTTA |"), std::string::npos) << md;
  EXPECT_NE(md.find("(s2s_cost_gain.png)"), std::string::npos) << md;
  EXPECT_NE(read(dir + "/s2s.csv").find("ETA,CTTA,21.2,21.2,50.0,84.0,1\n"), std::string::npos);
}

// One BM_MethodFrame entry as Google Benchmark writes it (an iteration, or an aggregate).
json::Value bench_entry(int index, int threads, const std::string& method, double t, const std::string& unit,
                        const std::string& aggregate = "") {
  json::Value b = json::Value::object();
  b["name"] = "BM_MethodFrame/method:" + std::to_string(index) + "/threads:" + std::to_string(threads) +
              "/min_time:3.000/real_time" + (aggregate.empty() ? "" : "_" + aggregate);
  b["run_type"] = aggregate.empty() ? "iteration" : "aggregate";
  if (!aggregate.empty()) b["aggregate_name"] = aggregate;
  b["real_time"] = t;
  b["time_unit"] = unit;
  b["label"] = method;
  return b;
}

std::string write_bench(const std::string& dir, const std::vector<json::Value>& entries) {
  json::Value doc = json::Value::object(), ctx = json::Value::object(), list = json::Value::array();
  ctx["comac_simd"] = "benchisa";
  ctx["date"] = "2026-12-25T13:00:00+00:00";
  doc["context"] = ctx;
  for (const json::Value& e : entries) list.push_back(e);
  doc["benchmarks"] = list;
  const std::string path = dir + "/bench.json";
  json::write_file(path, doc);
  return path;
}

TEST(TableReportCostGain, CostBenchGivesTheMsPerFrame) {
  const std::string dir = test::temp_dir("report-cost-bench");
  const Plan plan = three_row_plan(dir);
  ASSERT_EQ(plan.runs.size(), 3u);
  Collection c;
  c.files = {"a", "b", "c"};
  c.docs = {result(plan.runs[0], 20, 30, 55), result(plan.runs[1], 21.25, 50, 84), result(plan.runs[2], 21, 140, 100)};
  // Source one run of 12 ms; ETA three repetitions (230, 190, 200): the fastest, 190, is read,
  // not the aggregates; CoMAC its median aggregate alone (60 ms written in microseconds); the
  // 2-thread entries are another thread count and are not read.
  const std::string path = write_bench(dir, {bench_entry(0, 1, "source", 12, "ms"), bench_entry(9, 1, "eta", 230, "ms"),
                                             bench_entry(9, 1, "eta", 190, "ms"), bench_entry(9, 1, "eta", 200, "ms"),
                                             bench_entry(9, 1, "eta", 206.7, "ms", "mean"),
                                             bench_entry(9, 1, "eta", 200, "ms", "median"),
                                             bench_entry(10, 1, "comac", 60000, "us", "median"),
                                             bench_entry(10, 2, "comac", 1, "ms")});
  const CostBench cb = read_cost_bench(path, 1);
  EXPECT_EQ(cb.host, "benchisa isa, 1 thread(s), BM_MethodFrame in bench.json (2026-12-25)");
  ReportContext ctx;
  ctx.out = dir;
  ctx.preset_name = "test";
  ctx.preset = json::Value::object();
  ctx.command_line = "comac table";
  ctx.cost = &cb;
  write_table_report(plan, c, ctx);
  // Cheaper CoMAC (60 ms, +1.0) is now on the front beside ETA (190 ms, +1.25).
  EXPECT_EQ(read(dir + "/s2s_cost_gain.csv"),
            "method,gain_miou,gain_std,ms_per_frame,peak_mb,pareto,beyond_paper\n"
            "Source,0.00,0.00,12.0,55.0,1,0\nETA,1.25,0.00,190.0,84.0,1,1\nCoMAC,1.00,0.00,60.0,100.0,1,0\n");
  // The table keeps the runs' own ms/frame; the README says where the picture's came from.
  EXPECT_NE(read(dir + "/s2s.csv").find("ETA,CTTA,21.2,21.2,50.0,84.0,1\n"), std::string::npos);
  EXPECT_NE(read(dir + "/README.md").find("ms/frame from benchisa isa, 1 thread(s), BM_MethodFrame in bench.json"),
            std::string::npos);
}

// Bad cost files are errors naming the file and what is wrong, never a silent fallback.
TEST(TableReportCostGain, CostBenchErrorsNameTheFileAndTheEntry) {
  const std::string dir = test::temp_dir("report-cost-bench-errors");
  auto message = [](auto&& f) {
    try {
      f();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([&] { read_cost_bench(dir + "/absent.json", 1); }).find("absent.json: no such file"),
            std::string::npos);
  const std::string two = write_bench(dir, {bench_entry(10, 2, "comac", 80, "ms")});
  EXPECT_NE(message([&] { read_cost_bench(two, 1); }).find("no BM_MethodFrame entry at threads:1"), std::string::npos);
  const CostBench cb = read_cost_bench(two, 2);
  EXPECT_DOUBLE_EQ(cost_bench_ms(cb, "comac"), 80.0);
  EXPECT_NE(message([&] { cost_bench_ms(cb, "tent"); }).find("no BM_MethodFrame entry for method tent at threads:2 (it has comac)"),
            std::string::npos);
  const std::string unit = write_bench(dir, {bench_entry(10, 1, "comac", 80, "fortnights")});
  EXPECT_NE(message([&] { read_cost_bench(unit, 1); }).find("time_unit 'fortnights'"), std::string::npos);
  const std::string zero = write_bench(dir, {bench_entry(10, 1, "comac", 0, "ms")});
  EXPECT_NE(message([&] { read_cost_bench(zero, 1); }).find("expected a positive time"), std::string::npos);
}

}  // namespace
}  // namespace comac::cli
