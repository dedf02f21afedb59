// EATA's sample selection (Niu et al., ICML 2022; mariodoebler/test-time-adaptation:
// classification/methods/eata.py), with the points of a frame as the samples:
//   S1 = {i : e_i < E0}                        reliable (low entropy; E0 = 0.4 ln C)
//   S2 = {i in S1 : |cos(m_{t-1}, p_i)| < eps}  non-redundant (eps = 0.05); S2 = S1 while no
//                                              m exists yet (the first selecting frame)
//   weight_i = 1 / exp(e_i - E0) for i in S2   (detached); loss = mean_{S2} weight_i e_i
//   m_t = 0.9 m_{t-1} + 0.1 mean_{S2} p (the first time: mean_{S2} p); unchanged if S2 is empty
// cos(a, b) = a.b / max(|a| |b|, 1e-8) (torch.nn.functional.cosine_similarity's eps).
#pragma once
#include "tensor/tensor.h"

namespace comac::methods {

struct EataFilterArgs {
  double e0 = 0.0;
  double epsilon = 0.05;
};

struct EataSelection {
  IntTensor index;  // [|S2|] ascending point indices
  Tensor weight;    // [|S2|] exp(E0 - e_i)
  int64_t reliable = 0;  // |S1|
};

// entropy [n], probs [n, C]; m_prev [C], or null when there is no m yet.
void eata_select(EataSelection& out, const float* entropy, const float* probs, int64_t n, int64_t C,
                 const float* m_prev, const EataFilterArgs& args);
// The moving mean of the selected probabilities (m undefined: the first mean).
void eata_update_mean(Tensor& m, const float* probs, const IntTensor& selected, int64_t C);

}  // namespace comac::methods
