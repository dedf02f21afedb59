// MMTTA's pseudo-labels (Shin et al., CVPR 2022; no official code: after the CoMAC authors'
// re-implementation AronCao49/Latte:latte/tta/tools/mmtta.py), per point i and modality m:
//   Intra-PG  zbar^m = (z_fast^m + z_slow^m) / 2
//   Inter-PR  S^m = 0.5 [1 / (KL(p_slow || p_fast) + eps) + 1 / (KL(p_fast || p_slow) + eps)]
//             soft: y = argmax_c sum_m w^m zbar^m_c with w^m = S^m / sum_m' S^m'
//             hard: y = argmax zbar of the modality with the larger S (2D on a tie)
//   ignore (-100) where max_m S^m < threshold (0.3).
// eps (not in Latte) keeps S finite when the fast and slow models agree exactly (the first
// frame: both are the source model); KL is clamped at 0 against rounding. Latte normalises w^3D
// with the already normalised w^2D (a bug); here both use the same sum. Computed in double.
#pragma once
#include <cstdint>

namespace comac::methods {

struct MmttaLabelArgs {
  double ignore = 0.3;
  double kl_eps = 1e-8;
  bool hard = false;
};

// z_fast[m], z_slow[m]: [n, C] logits of modality m (both null: modality absent; the 3D one
// must be present). y [n] out; s_out[m] [n] out when not null (S^m per point).
void mmtta_pseudo_labels(int32_t* y, const float* const z_fast[2], const float* const z_slow[2], int64_t n,
                         int64_t C, const MmttaLabelArgs& args, float* const s_out[2] = nullptr);

}  // namespace comac::methods
