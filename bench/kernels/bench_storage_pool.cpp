// What a frame's tensor allocations cost: the StoragePool (small size classes, large blocks
// first fit in chunks with coalescing) against glibc's aligned_alloc/free on the same trace.
// The trace is frame-like: 2000 requests, sizes log-uniform from 64 B to 4 MiB, each block
// released after a random number of later requests (most soon, some at the frame's end), and
// every page of a block written once, as a tensor's producer would. Args: impl (0 pool,
// 1 glibc), threads (each thread runs the trace; one pool, shared, as in the teacher jobs).
#include <benchmark/benchmark.h>
#include <omp.h>

#include <cmath>
#include <cstdlib>
#include <random>
#include <vector>

#include "tensor/storage.h"

using namespace comac;

namespace {
struct Request {
  size_t bytes;
  int release_after;  // index of the request after which it is released (n: at frame end)
};

std::vector<Request> frame_trace(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> lg(std::log(64.0), std::log(4.0 * (1 << 20)));
  std::geometric_distribution<int> life(0.05);
  std::vector<Request> t(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    t[static_cast<size_t>(i)].bytes = static_cast<size_t>(std::exp(lg(rng)));
    const int after = i + 1 + life(rng);
    t[static_cast<size_t>(i)].release_after = after < n ? after : n;
  }
  return t;
}

void touch(void* p, size_t bytes) {
  char* c = static_cast<char*>(p);
  for (size_t o = 0; o < bytes; o += 4096) c[o] = 1;
}

// One frame of the trace; `alloc`/`release` are the implementation under test.
template <class Alloc, class Release>
void run_frame(const std::vector<Request>& t, std::vector<std::vector<int>>& due, std::vector<void*>& ptr,
               std::vector<size_t>& cap, Alloc alloc, Release release) {
  const int n = static_cast<int>(t.size());
  for (int i = 0; i <= n; ++i) {
    if (i < n) {
      ptr[static_cast<size_t>(i)] = alloc(t[static_cast<size_t>(i)].bytes, &cap[static_cast<size_t>(i)]);
      touch(ptr[static_cast<size_t>(i)], t[static_cast<size_t>(i)].bytes);
    }
    for (int j : due[static_cast<size_t>(i)]) release(ptr[static_cast<size_t>(j)], cap[static_cast<size_t>(j)]);
  }
}
}  // namespace

static void BM_FrameAllocations(benchmark::State& state) {
  const bool pool_impl = state.range(0) == 0;
  const int threads = static_cast<int>(state.range(1));
  constexpr int kRequests = 2000;
  StoragePool pool;
  std::vector<std::vector<Request>> traces;
  for (int t = 0; t < threads; ++t) traces.push_back(frame_trace(kRequests, 11 + t));
  for (auto _ : state) {
    pool.begin_frame();
#pragma omp parallel num_threads(threads)
    {
      const std::vector<Request>& t = traces[static_cast<size_t>(omp_get_thread_num())];
      std::vector<std::vector<int>> due(kRequests + 1);
      for (int i = 0; i < kRequests; ++i) due[static_cast<size_t>(t[static_cast<size_t>(i)].release_after)].push_back(i);
      std::vector<void*> ptr(kRequests);
      std::vector<size_t> cap(kRequests);
      if (pool_impl)
        run_frame(
            t, due, ptr, cap, [&](size_t b, size_t* c) { return pool.allocate(b, c); },
            [&](void* p, size_t c) { pool.release(p, c); });
      else
        run_frame(
            t, due, ptr, cap,
            [](size_t b, size_t* c) {
              *c = b;
              return std::aligned_alloc(64, (b + 63) / 64 * 64);
            },
            [](void* p, size_t) { std::free(p); });
    }
    pool.end_frame();
  }
  state.counters["allocs/s"] =
      benchmark::Counter(static_cast<double>(kRequests) * threads, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["threads"] = threads;
  if (pool_impl) {
    const PoolStats s = pool.stats();
    state.counters["pool_held_MB"] = static_cast<double>(s.bytes_held) / (1 << 20);
    state.counters["frame_MB"] = static_cast<double>(s.frame_transient) / (1 << 20);
  }
}
BENCHMARK(BM_FrameAllocations)
    ->ArgNames({"impl", "threads"})
    ->ArgsProduct({{0, 1}, {1, 2}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
