// xMUDA's 2D network, UNetResNet34 (xmuda/models/resnet34_unet.py), with configurable depth
// and width so that a ResNet-18-like, narrower variant serves small devices.
//
//   pad the image right/bottom to a multiple of 16
//   conv1 7x7 (3 -> w0, stride 1) + BN + ReLU                      = e0  (full resolution)
//   max-pool 3x3/2, layer1 (w0, blocks[0])                          = e1  (/2)
//   layer2 (w1, stride 2) = e2 (/4); layer3 (w2, stride 2) + dropout = e3 (/8)
//   layer4 (w3, stride 2) + dropout                                       (/16)
//   decoder per level: ConvT 2x2/2 + BN + ReLU, concat [skip, up], Conv3x3 + BN + ReLU; the
//   last Conv3x3 (2 w0 -> w0) has no BN/ReLU. Output: w0 features per pixel of the padded map.
// BasicBlocks: conv3x3-BN-ReLU-conv3x3-BN + identity (1x1 stride-2 conv + BN when the shape
// changes), ReLU. Encoder convs bias-free, decoder convs with bias (as xMUDA). Weights are
// initialised as torchvision's ResNet (Kaiming normal, fan_out) since no ImageNet weights are
// available here; the net is trained from scratch on the simulated source domain.
#pragma once
#include <memory>
#include <vector>

#include "autograd/nn/batch_norm.h"
#include "autograd/nn/conv2d.h"
#include "autograd/nn/module.h"

namespace comac::models {

struct UNetResNetConfig {
  std::vector<int64_t> widths = {64, 128, 256, 512};  // ResNet34
  std::vector<int64_t> blocks = {3, 4, 6, 3};
  float dropout = 0.4f;
  int64_t feature_dim() const { return widths[0]; }
};

class BasicBlock : public ag::Module {
 public:
  BasicBlock(int64_t ci, int64_t co, int64_t stride, Rng& rng);
  ag::Var forward(const ag::Var& x);

 private:
  ag::Conv2d conv1_, conv2_;
  ag::BatchNorm bn1_, bn2_;
  std::unique_ptr<ag::Conv2d> down_conv_;
  std::unique_ptr<ag::BatchNorm> down_bn_;
};

class UNetResNet : public ag::Module {
 public:
  UNetResNet(const UNetResNetConfig& cfg, Rng& rng);
  // image [1, 3, H, W] (a constant) -> features [1, w0, Hp, Wp], Hp, Wp the padded size
  // (multiples of 16). Pixel (r, c) of the image is pixel (r, c) of the map.
  ag::Var forward(const Tensor& image);
  // The features at the given pixels of the padded map only ([M, 2] row, col) -> [M, w0]: the
  // same values as gathering forward()'s map there (up to float summation order), but the last
  // conv, full resolution and 2 w0 -> w0 channels (~17% of UNetResNet34's forward FLOPs), runs
  // at those pixels alone (kernels/conv2d.h, a pixel list). What Net2D uses.
  ag::Var forward_at(const Tensor& image, const IntTensor& pixels);
  const UNetResNetConfig& config() const { return cfg_; }
  // Per-frame dropout draws come from this generator (part of the saved state).
  Rng& dropout_rng() { return dropout_rng_; }

 private:
  struct DecoderStage {
    std::unique_ptr<ag::ConvTranspose2d> up;
    std::unique_ptr<ag::BatchNorm> up_bn;
    std::unique_ptr<ag::Conv2d> conv;
    std::unique_ptr<ag::BatchNorm> conv_bn;  // null for the last stage
  };
  // Everything up to the last decoder stage's conv; returns that conv's two inputs.
  struct LastInputs {
    ag::Var skip, up;
  };
  LastInputs forward_to_last(const Tensor& image);
  UNetResNetConfig cfg_;
  ag::Conv2d conv1_;
  ag::BatchNorm bn1_;
  std::vector<std::vector<std::unique_ptr<BasicBlock>>> layers_;
  std::vector<DecoderStage> dec_;
  Rng dropout_rng_;
};

// Zero-pads an image [1, C, H, W] right and bottom to multiples of `m`.
Tensor pad_to_multiple(const Tensor& image, int64_t m);

}  // namespace comac::models
