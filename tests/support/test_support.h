// Helpers shared by the test suites.
#pragma once
#include <cstdint>
#include <string>

#include "tensor/random.h"
#include "tensor/tensor.h"

namespace comac::test {

// ../shared/data (COMAC_SHARED_DATA set by CTest), or "" when absent.
std::string shared_data_dir();
// True when the test runs under a user-mode emulator (the cross builds' qemu sets COMAC_EMULATED
// through CMAKE_CROSSCOMPILING_EMULATOR): tests whose oracle is far slower emulated than natively
// then run a smaller configuration, which each names where it checks this.
bool under_emulation();
// A fresh temporary folder for one test.
std::string temp_dir(const std::string& tag);
// Tensor of uniform values in [lo, hi).
Tensor random_tensor(const Shape& s, Rng& rng, float lo = -1.0f, float hi = 1.0f);
// max |a - b| / (atol + rtol |b|) over all elements (<= 1 means within tolerance); shapes must match.
double max_scaled_error(const Tensor& a, const Tensor& b, double atol, double rtol);
double max_abs_diff(const Tensor& a, const Tensor& b);
// max |a - b| / max |b| (infinite when a holds a NaN or an infinity): an error against the
// result's scale, for kernels whose rounding is absolute in a transformed domain (Winograd).
double rel_to_max(const Tensor& a, const Tensor& b);
bool bitwise_equal(const Tensor& a, const Tensor& b);

// Counts calls of the global operator new in this process (tests that assert a warm loop
// allocates nothing). Linking this in replaces operator new for the test binary only.
uint64_t operator_new_calls();
// The same on the calling thread only.
uint64_t thread_operator_new_calls();
// Counts calls of malloc, calloc, realloc and the aligned allocators in this process (Eigen's
// packing buffers, OpenMP, everything). Linking this in replaces malloc for the test binary.
uint64_t malloc_calls();
bool malloc_counter_active();  // false under AddressSanitizer (no replacement, no counts)
// Counts the calls made from one loaded shared library's own code apart (ignored_malloc_calls),
// e.g. "libgomp", whose runtime allocates a team for every parallel region it enters with one
// thread. Call before counting; false when no such library is loaded.
bool malloc_counter_ignore_library(const char* name_fragment);
uint64_t ignored_malloc_calls();

}  // namespace comac::test
