// The 2D branch: UNetResNet over the camera image, its per-pixel features read at each
// LiDAR point's pixel, then a linear classifier (and xMUDA's optional second head).
//   z^2D = g(x^2D) [N, F] (paper notation: g is the extractor, f the classifier)
#pragma once
#include <memory>

#include "autograd/nn/linear.h"
#include "comac/models/net_output.h"
#include "comac/models/unet_resnet.h"

namespace comac::models {

struct Net2DConfig {
  UNetResNetConfig unet;
  int64_t classes = 11;
  bool dual_head = false;
};

class Net2D : public ag::Module {
 public:
  Net2D(const Net2DConfig& cfg, Rng& rng);
  // image [3, H, W] (or [1, 3, H, W]); pixels [N, 2] (row, col) inside the image.
  NetOutput forward(const Tensor& image, const IntTensor& pixels);
  const Net2DConfig& config() const { return cfg_; }
  int64_t feature_dim() const { return cfg_.unet.feature_dim(); }
  UNetResNet& backbone() { return unet_; }

 private:
  Net2DConfig cfg_;
  UNetResNet unet_;
  ag::Linear head_;
  std::unique_ptr<ag::Linear> head2_;
};

}  // namespace comac::models
