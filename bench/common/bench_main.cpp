// Shared main of every bench_* binary: records the build's instruction set, the default
// thread count and the pool statistics in the JSON context, then runs the benchmarks.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>

#include "tensor/threads.h"

int main(int argc, char** argv) {
  comac::ensure_passive_wait_policy(argc, argv);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::AddCustomContext("comac_arch", comac::build_arch());
  benchmark::AddCustomContext("comac_simd", comac::build_simd());
  benchmark::AddCustomContext("omp_wait_policy", std::getenv("OMP_WAIT_POLICY"));
  benchmark::AddCustomContext("comac_default_threads", std::to_string(comac::num_threads()));
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
