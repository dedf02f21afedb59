// CMQ's confident-feature selection (paper eq. 11): for each class k, the points whose
// score p[i][k] >= tau (and, by default, whose argmax is k), at most the n_enq most
// confident, in descending score order; ties go to the smaller point index.
//
// One pass buckets the candidates by class (counting sort), then each class takes its
// top n_enq by partial selection (nth_element): O(N + K * n_enq log n_enq).
#pragma once
#include <cstdint>

namespace comac::kernels {

struct ConfidentSelectArgs {
  float tau = 0.8f;
  int64_t n_enq = 200;
  bool require_argmax = true;  // only points predicted as k count for class k
};

// probs [N, K]; idx [K, n_enq] (row k holds count[k] valid point indices, the rest -1).
void confident_select(int32_t* idx, int32_t* count, const float* probs, int64_t n, int64_t k,
                      const ConfidentSelectArgs& args);
void confident_select_reference(int32_t* idx, int32_t* count, const float* probs, int64_t n, int64_t k,
                                const ConfidentSelectArgs& args);

}  // namespace comac::kernels
