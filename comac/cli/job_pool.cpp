#include "comac/cli/job_pool.h"

#include <fcntl.h>
#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <map>

#include "tensor/error.h"

namespace comac::cli {

namespace {
pid_t spawn(const Job& job, int slot, int threads) {
  const pid_t pid = ::fork();
  COMAC_CHECK(pid >= 0, "job pool: fork failed for ", job.label);
  if (pid > 0) return pid;
  // Child: pin, redirect, exec this binary.
  const int ncpu = static_cast<int>(::sysconf(_SC_NPROCESSORS_ONLN));
  cpu_set_t set;
  CPU_ZERO(&set);
  for (int i = 0; i < threads; ++i) CPU_SET((slot * threads + i) % std::max(ncpu, 1), &set);
  ::sched_setaffinity(0, sizeof set, &set);
  const int fd = ::open(job.log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd >= 0) {
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::close(fd);
  }
  std::vector<std::string> words = {"comac"};
  words.insert(words.end(), job.args.begin(), job.args.end());
  words.push_back("--threads");
  words.push_back(std::to_string(threads));
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  ::execv("/proc/self/exe", argv.data());
  std::perror("execv");
  ::_exit(127);
}
}  // namespace

std::vector<int> run_jobs(const std::vector<Job>& jobs, int parallel, int threads_per_job) {
  COMAC_CHECK(parallel >= 1 && threads_per_job >= 1, "job pool: ", parallel, " jobs of ", threads_per_job,
              " threads");
  std::vector<int> codes(jobs.size(), -1);
  std::map<pid_t, std::pair<size_t, int>> running;  // pid -> (job, slot)
  std::vector<bool> slot_busy(static_cast<size_t>(parallel), false);
  std::map<pid_t, std::chrono::steady_clock::time_point> started;
  size_t next = 0;
  while (next < jobs.size() || !running.empty()) {
    while (next < jobs.size() && static_cast<int>(running.size()) < parallel) {
      int slot = 0;
      while (slot_busy[slot]) ++slot;
      slot_busy[slot] = true;
      const pid_t pid = spawn(jobs[next], slot, threads_per_job);
      running[pid] = {next, slot};
      started[pid] = std::chrono::steady_clock::now();
      std::printf("  started  %s (log %s)\n", jobs[next].label.c_str(), jobs[next].log.c_str());
      std::fflush(stdout);
      ++next;
    }
    int status = 0;
    const pid_t pid = ::wait(&status);
    if (pid < 0) break;
    auto it = running.find(pid);
    if (it == running.end()) continue;
    const size_t j = it->second.first;
    slot_busy[it->second.second] = false;
    codes[j] = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started[pid]).count();
    std::printf("  %s %s in %.0f s\n", codes[j] == 0 ? "finished" : "FAILED  ", jobs[j].label.c_str(), s);
    std::fflush(stdout);
    running.erase(it);
  }
  return codes;
}

}  // namespace comac::cli
