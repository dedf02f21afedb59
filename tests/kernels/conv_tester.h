// The one conv2d tester (kernels/conv2d.h): a case is a shape plus an input descriptor (one
// tensor or two stacked parts, the BN + ReLU pre-op on or off, a pixel list or the whole map),
// and check_conv runs it through every algorithm that applies (Auto, Im2col, Winograd4,
// Winograd2, Reference) against one oracle built independently of the descriptor code: the
// whole-map reference conv of the test's own stacked, activated input, read at the pixels
// (and dy scattered to them, duplicates summed). Forward outputs sit between NaN sentinels
// (test_conv2d_util.h) and start as sentinel; gradients accumulate onto random values and
// their increments are compared. Auto must give the bits of the algorithm conv2d_auto_algo
// names; with `threads`, every algorithm the same bits at 1 and 2 threads.
#pragma once
#include <cstdint>
#include <string>

#include "kernels/conv2d.h"
#include "tensor/random.h"

namespace comac::test {

struct ConvCase {
  kernels::Conv2dShape s;
  int64_t head = 0;     // channels of the head part (0: one tensor)
  bool preop = false;   // BN + ReLU pre-op on the x part
  int64_t pixels = -1;  // >= 0: y at this many pixels (corners, edge midpoints, a repeat, then random)
  bool bias = true;
  std::string str() const;
};

// Tolerance of rel_to_max (max |got - oracle| / max |oracle|) per algorithm: Winograd's
// rounding is absolute in the transformed domain, ~1e-5 (F(4x4)) and ~1e-6 (F(2x2)) of the
// output's scale at the UNetResNet34 shapes (bench_winograd, counter rel_err); 1e-5 for im2col
// and the reference, whose gradient increments over O(1) starting values round at ~1e-6 of
// the smallest maps' gradients.
double conv_tolerance(kernels::ConvAlgo a);

// Checks one case (gtest failures name the case and the algorithm); returns the number of
// algorithms checked (under emulation the Reference is the oracle only, not re-run: see
// under_emulation in tests/support/test_support.h).
int check_conv(const ConvCase& c, Rng& rng, bool threads = false);

// The four input kinds for a shape, cycled by index: one tensor, two parts, one tensor with
// the pre-op, two parts with the pre-op (two parts need Ci >= 2).
ConvCase conv_case_kind(const kernels::Conv2dShape& s, int kind, bool bias = true);

}  // namespace comac::test
