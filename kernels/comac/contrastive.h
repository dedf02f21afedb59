// The class-wise contrastive loss of CoMAC (paper eq. 14), forward and gradient fused.
//
// Anchors a_i [M, F] with classes c_i; queues q [K * Nq, F] (class k at rows k Nq ..).
// With s_ij = <a_i, q_j> / T, P(i) = the queue of c_i, and the denominator set D(i) = the
// other queues (printed: negatives only) or all queues:
//   printed ratio:  L_i = -(1 / Nq) sum_{p in P} exp(s_ip) / sum_{n in D} exp(s_in)
//   log ratio:      L_i = -(1 / Nq) sum_{p in P} log( exp(s_ip) / sum_{n in D} exp(s_in) )
//   L = sum_i L_i (printed) or mean_i L_i.
// The queue entries are constants (no gradient), so the gradient is dL/da_i = (1/T) sum_j
// G_ij q_j with G_ij = dL_i/ds_ij. Anchors are processed in blocks of kBlock: one GEMM makes
// the block's similarities [kBlock, K Nq], the per-class sums of exp(s - max) give L_i, the
// same buffer is overwritten with G, and a second GEMM gives the block's gradient. The
// similarity matrix never exists for all anchors at once (2200 x 45056 floats would be 400 MB).
#pragma once
#include <cstdint>

namespace comac::kernels {

struct ContrastiveArgs {
  bool log_ratio = false;         // false: the ratio as printed (no log)
  float temperature = 1.0f;       // printed: none (1)
  bool denominator_all = false;   // false: negatives only, as printed
  bool mean_reduction = false;    // false: sum over anchors, as printed
};

// Returns the loss; when da is not null, accumulates dL/da * dloss into da [M, F].
double class_contrastive_forward_backward(float* da, float dloss, const float* a, const int32_t* cls,
                                          const float* q, int64_t m, int64_t f, int64_t k, int64_t nq,
                                          const ContrastiveArgs& args);
double class_contrastive_reference(float* da, float dloss, const float* a, const int32_t* cls, const float* q,
                                   int64_t m, int64_t f, int64_t k, int64_t nq, const ContrastiveArgs& args);

}  // namespace comac::kernels
