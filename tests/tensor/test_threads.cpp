#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <thread>

#include "tensor/error.h"
#include "tensor/threads.h"

using namespace comac;

namespace {
double cpu_seconds() {
  rusage u;
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
}  // namespace

// No thread spins when idle: after a parallel region, a 300 ms pause costs (almost) no CPU.
TEST(Threads, IdleWorkersSleep) {
  ASSERT_NE(std::getenv("OMP_WAIT_POLICY"), nullptr) << "the test main sets the wait policy";
  set_num_threads(2);
  double sink = 0;
#pragma omp parallel for num_threads(2) reduction(+ : sink)
  for (int i = 0; i < 1000000; ++i) sink += i * 1e-9;
  EXPECT_GT(sink, 0);
  const double c0 = cpu_seconds();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const double idle_cpu = cpu_seconds() - c0;
  EXPECT_LT(idle_cpu, 0.03) << "the process burned " << idle_cpu << " s of CPU while idle";
}

TEST(Threads, ThreadsForSkipsTinyWork) {
  set_num_threads(2);
  EXPECT_EQ(threads_for(10), 1);
  EXPECT_EQ(threads_for(1 << 20), 2);
  set_num_threads(1);
  EXPECT_EQ(threads_for(1 << 20), 1);
  set_num_threads(2);
  EXPECT_THROW(set_num_threads(0), Error);
}

TEST(Threads, AScopedCountIsTheCallingThreadsAlone) {
  set_num_threads(2);
  {
    ScopedThreadCount one(1);
    EXPECT_EQ(num_threads(), 1);
    EXPECT_EQ(threads_for(int64_t{1} << 30), 1);
    int seen = -1;
    std::thread other([&] { seen = num_threads(); });  // another thread keeps the process count
    other.join();
    EXPECT_EQ(seen, 2);
    {
      ScopedThreadCount three(3);
      EXPECT_EQ(num_threads(), 3);
    }
    EXPECT_EQ(num_threads(), 1);
  }
  EXPECT_EQ(num_threads(), 2);
  EXPECT_THROW(ScopedThreadCount bad(0), Error);
}

