// Thread control. Every parallel region in comac asks num_threads(), so a run uses exactly
// the count it was given (default 2, or COMAC_THREADS), whatever OMP_NUM_THREADS says.
#pragma once

namespace comac {

int num_threads();
// Sets the count for comac's own parallel regions and for Eigen's GEMM. n >= 1.
void set_num_threads(int n);
// Reads COMAC_THREADS (default 2); a value that is not a positive integer is a comac::Error.
int threads_from_env();
// Makes idle OpenMP threads sleep instead of spin (OMP_WAIT_POLICY=PASSIVE) unless the user
// chose a policy. libgomp reads the variable when it loads, before main, so a process that
// lacks it re-executes itself once with it set. Call first thing in main(). On a machine with
// more runnable threads than cores, spinning waiters turn a millisecond frame into seconds.
void ensure_passive_wait_policy(int argc, char** argv);
// Names the instruction set the library was built for ("native" or the portable -march).
const char* build_arch();

}  // namespace comac
