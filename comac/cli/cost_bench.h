// The cost-gain picture's ms/frame from a quiet side-by-side timing instead of each run's wall
// clock: a Google Benchmark JSON of bench_comac's BM_MethodFrame (every method's adaptation
// frame timed in one run on one host, interleaved), read by `comac table --cost-bench FILE`.
// A run's own ms/frame is whatever the host gave it while other runs and builds shared the
// cores; the benchmark's figures are comparable with each other.
#pragma once
#include <map>
#include <string>

namespace comac::cli {

struct CostBench {
  std::string path;
  std::string host;  // "<simd> isa, N thread(s), BM_MethodFrame in <file> (<date>)"
  int threads = 0;
  std::map<std::string, double> ms_per_frame;  // method name (as comac adapt --method takes it) -> ms
};

// The BM_MethodFrame entries at `threads` threads of the Google Benchmark JSON at `path`: per
// method the fastest of its repetitions (on a shared host the others carry what else ran: the
// spread between repetitions there is 20-30%, one-sided), its median aggregate when the file
// kept only the aggregates (--benchmark_report_aggregates_only). Errors (naming
// the file and the entry): not such a file, no BM_MethodFrame entry at that thread count, a
// time unit it does not know, a non-finite or non-positive time.
CostBench read_cost_bench(const std::string& path, int threads);
// The entry for `method`; an error naming the file and the methods it has when it has none.
double cost_bench_ms(const CostBench& bench, const std::string& method);

}  // namespace comac::cli
