#include "comac/cli/cost_bench.h"

#include <cmath>
#include <filesystem>

#include "comac/util/json.h"
#include "tensor/error.h"

namespace comac::cli {
namespace {
double to_ms(double t, const std::string& unit, const std::string& where) {
  if (unit == "ns") return t * 1e-6;
  if (unit == "us") return t * 1e-3;
  if (unit == "ms") return t;
  if (unit == "s") return t * 1e3;
  throw_error(str(where, ": time_unit '", unit, "', expected ns, us, ms or s"));
}
// "BM_MethodFrame/method:3/threads:2/..." -> 2; -1 when the name has no threads field.
int threads_of(const std::string& name) {
  const size_t at = name.find("/threads:");
  if (at == std::string::npos) return -1;
  return std::atoi(name.c_str() + at + 9);
}
}  // namespace

CostBench read_cost_bench(const std::string& path, int threads) {
  COMAC_CHECK(std::filesystem::is_regular_file(path), "--cost-bench ", path, ": no such file");
  const json::Value doc = json::parse_file(path);
  COMAC_CHECK(doc.is_object() && doc.has("benchmarks"), "--cost-bench ", path,
              ": not a Google Benchmark JSON (no \"benchmarks\"; bench_comac --benchmark_out=FILE writes one)");
  CostBench cb;
  cb.path = path;
  cb.threads = threads;
  std::map<std::string, double> fastest, median;
  for (const json::Value& b : doc.at("benchmarks").as_array("benchmarks")) {
    const std::string name = b.at("name").as_string("name");
    if (name.rfind("BM_MethodFrame/", 0) != 0 || threads_of(name) != threads) continue;
    const std::string where = "--cost-bench " + path + ", " + name;
    COMAC_CHECK(b.has("label"), where, ": no label (the method's name)");
    const std::string method = b.at("label").as_string("label");
    const bool aggregate = b.has("run_type") && b.at("run_type").as_string("run_type") == "aggregate";
    if (aggregate && b.at("aggregate_name").as_string("aggregate_name") != "median") continue;
    const double ms = to_ms(b.at("real_time").as_number("real_time"), b.at("time_unit").as_string("time_unit"), where);
    COMAC_CHECK(std::isfinite(ms) && ms > 0, where, ": real_time ", ms, " ms, expected a positive time");
    if (aggregate)
      median[method] = ms;
    else if (!fastest.count(method) || ms < fastest[method])
      fastest[method] = ms;
  }
  cb.ms_per_frame = median;  // only where the file kept the aggregates alone
  for (const auto& [m, ms] : fastest) cb.ms_per_frame[m] = ms;
  COMAC_CHECK(!cb.ms_per_frame.empty(), "--cost-bench ", path, ": no BM_MethodFrame entry at threads:", threads,
              " (the runs' thread count; bench_comac --benchmark_filter=BM_MethodFrame writes them)");
  std::string simd = "unknown", date;
  if (doc.has("context")) {
    const json::Value& c = doc.at("context");
    if (c.has("comac_simd")) simd = c.at("comac_simd").as_string("comac_simd");
    if (c.has("date")) date = c.at("date").as_string("date").substr(0, 10);
  }
  cb.host = simd + " isa, " + std::to_string(threads) + " thread(s), BM_MethodFrame in " +
            std::filesystem::path(path).filename().string() + (date.empty() ? "" : " (" + date + ")");
  return cb;
}

double cost_bench_ms(const CostBench& bench, const std::string& method) {
  const auto it = bench.ms_per_frame.find(method);
  if (it != bench.ms_per_frame.end()) return it->second;
  std::string have;
  for (const auto& [m, ms] : bench.ms_per_frame) have += (have.empty() ? "" : ", ") + m;
  throw_error(str("--cost-bench ", bench.path, ": no BM_MethodFrame entry for method ", method, " at threads:",
                  bench.threads, " (it has ", have, ")"));
}

}  // namespace comac::cli
