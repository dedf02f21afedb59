// Thread control. Every parallel region in comac asks num_threads(), so a run uses exactly
// the count it was given (default 2, or COMAC_THREADS), whatever OMP_NUM_THREADS says.
#pragma once
#include <cstdint>

namespace comac {

int num_threads();
// Threads for a parallel region over `work` units (elements, rows x columns, FLOP / 64 ...):
// 1 below `min_per_thread` units per thread, so that tiny kernels never pay for waking a
// thread (on a loaded machine one wake-up costs a scheduler slice, not microseconds).
int threads_for(int64_t work, int64_t min_per_thread = 32768);
// Sets the count for comac's own parallel regions and for Eigen's GEMM. n >= 1.
void set_num_threads(int n);
// Gives the calling thread its own count for its lifetime (then the previous one), whatever
// set_num_threads() says: the asynchronous mode's two threads run one core each.
class ScopedThreadCount {
 public:
  explicit ScopedThreadCount(int n);
  ~ScopedThreadCount();
  ScopedThreadCount(const ScopedThreadCount&) = delete;
  ScopedThreadCount& operator=(const ScopedThreadCount&) = delete;

 private:
  int previous_;
};
// Reads COMAC_THREADS (default 2); a value that is not a positive integer is a comac::Error.
int threads_from_env();
// Makes idle OpenMP threads sleep instead of spin (OMP_WAIT_POLICY=PASSIVE) unless the user
// chose a policy. libgomp reads the variable when it loads, before main, so a process that
// lacks it re-executes itself once with it set. Call first thing in main(). On a machine with
// more runnable threads than cores, spinning waiters turn a millisecond frame into seconds.
void ensure_passive_wait_policy(int argc, char** argv);
// Names the instruction set the library was built for ("native" or the portable -march).
const char* build_arch();
// The widest SIMD level the compiler was allowed to use in this build (from its predefined
// macros, so "native" resolves to what this build's host had): "avx512", "avx2", "avx",
// "sse4.2" or "sse2". Results differ in their last bits between levels (GEMM and the
// reductions vectorise differently), never between thread counts.
const char* build_simd();

}  // namespace comac
