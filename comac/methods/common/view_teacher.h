// A teacher over N test-time views (CoMAC's eq. 3-4, CoTTA's augmentation-averaged teacher):
// which views each modality has (2D resizes, 3D rotations; views.h), a model's forward on the
// raw input or any one view, and the mean of a per-point quantity over the views, summed in
// view order so the bits do not depend on how (or on which threads) the views were computed.
#pragma once
#include <vector>

#include "comac/methods/common/modal_forward.h"

namespace comac::methods {

struct ViewSet {
  std::vector<double> resize;  // 2D: image scale factors
  std::vector<double> rotate;  // 3D: rotations about z, degrees
  int count(int modality) const { return static_cast<int>(modality == k2D ? resize.size() : rotate.size()); }
};

// `model`'s modality m on view v of f (v = -1: the raw input), with no gradients recorded
// (the guard is per thread, so this runs inside a job).
models::NetOutput view_forward(const models::SourceModel& model, int m, int v, const data::Frame& f,
                               const ViewSet& views);

// Running mean of tensors of one shape: add each view's, then mean() = sum / count.
class ViewMean {
 public:
  void add(const Tensor& x);
  Tensor mean();  // the sum scaled in place by 1 / count (the object is then spent)
  int count() const { return n_; }

 private:
  Tensor sum_;
  int n_ = 0;
};

}  // namespace comac::methods
