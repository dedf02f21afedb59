// Runs independent jobs (subprocesses of this same binary) N at a time, each pinned to its own
// CPUs with its own thread count, its output going to a log file. Used by comac table / sweep
// so that methods run side by side on a multi-core machine.
#pragma once
#include <string>
#include <vector>

namespace comac::cli {

struct Job {
  std::vector<std::string> args;  // words after the program name, e.g. {"adapt", "--method", "tent", ...}
  std::string log;                // file for its stdout and stderr
  std::string label;              // for the progress lines
};

// Runs every job; returns the exit code of each (0 = success). jobs >= 1; threads_per_job
// CPUs are given to each job (job i gets CPUs [i * t, (i + 1) * t) modulo the machine's).
std::vector<int> run_jobs(const std::vector<Job>& jobs, int parallel, int threads_per_job);

}  // namespace comac::cli
