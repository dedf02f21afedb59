// Runs a computation at 1 and at 2 threads and restores the default, for the tests that hold
// a kernel bit-identical across thread counts.
#pragma once
#include "tensor/threads.h"

namespace comac::test {

template <class Fn>
auto at_threads(int n, Fn&& fn) {
  const int prev = num_threads();
  set_num_threads(n);
  auto out = fn();
  set_num_threads(prev);
  return out;
}

}  // namespace comac::test
