// Pseudo-labels shared by Pslabel and xMUDA-pl: the cross-modal mean of the two modalities'
// probabilities, and the per-class median-confidence filter (the paper's appendix: "pseudo-
// labels with confidence scores less than the median score of their predicted class are
// filtered out"; valeoai/xmuda:xmuda/data/utils/refine_pseudo_labels.py also caps the
// threshold at 0.9).
#pragma once
#include "tensor/tensor.h"

namespace comac::methods {

// 0.5 * p2d + 0.5 * p3d [N, C] (AronCao49/Latte:latte/tta/tools/pslabel.py); p2d undefined
// (no camera): p3d itself.
Tensor cross_modal_mean(const Tensor& p2d, const Tensor& p3d);

// labels [N] = argmax of probs [N, C]; then, for each predicted class, the points whose
// confidence (max probability) is below min(median, cap) become -100. The median of a class
// with an even count is the lower of the two middle values (torch.median, which xMUDA calls).
// cap >= 1 gives the plain median (the paper's text). A NaN confidence gives -100.
IntTensor median_filtered_labels(const Tensor& probs, double cap);

}  // namespace comac::methods
