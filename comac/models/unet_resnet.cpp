#include "comac/models/unet_resnet.h"

#include <cmath>

#include "autograd/ops/basic.h"
#include "autograd/ops/dropout.h"
#include "autograd/ops/norm.h"
#include "autograd/ops/pool.h"

namespace comac::models {

namespace {
// torchvision's ResNet init: kaiming_normal_(mode='fan_out', nonlinearity='relu').
void kaiming_fan_out(ag::Conv2d& c, Rng& rng) {
  Tensor& w = c.weight.value();
  const double fan_out = static_cast<double>(w.size(0)) * w.size(2) * w.size(3);
  const float sd = static_cast<float>(std::sqrt(2.0 / fan_out));
  for (int64_t i = 0; i < w.numel(); ++i) w[i] = sd * rng.normal();
}
}  // namespace

BasicBlock::BasicBlock(int64_t ci, int64_t co, int64_t stride, Rng& rng)
    : conv1_(ci, co, 3, stride, 1, false, rng), conv2_(co, co, 3, 1, 1, false, rng), bn1_(co), bn2_(co) {
  kaiming_fan_out(conv1_, rng);
  kaiming_fan_out(conv2_, rng);
  register_module("conv1", &conv1_);
  register_module("bn1", &bn1_);
  register_module("conv2", &conv2_);
  register_module("bn2", &bn2_);
  if (stride != 1 || ci != co) {
    down_conv_ = std::make_unique<ag::Conv2d>(ci, co, 1, stride, 0, false, rng);
    down_bn_ = std::make_unique<ag::BatchNorm>(co);
    kaiming_fan_out(*down_conv_, rng);
    register_module("downsample.0", down_conv_.get());
    register_module("downsample.1", down_bn_.get());
  }
}

ag::Var BasicBlock::forward(const ag::Var& x) {
  // bn1 + ReLU folded into conv2's input (never stored), bn2 + add + ReLU fused: of the
  // block's intermediates only the two conv outputs are kept for backward.
  ag::Var id = down_conv_ ? down_bn_->forward(down_conv_->forward(x)) : x;
  return bn2_.forward_relu(conv2_.forward_bn_relu_input(bn1_, conv1_.forward(x)), id);
}

UNetResNet::UNetResNet(const UNetResNetConfig& cfg, Rng& rng)
    : cfg_(cfg), conv1_(3, cfg.widths.at(0), 7, 1, 3, false, rng), bn1_(cfg.widths.at(0)), dropout_rng_(rng.split()) {
  COMAC_CHECK(cfg.widths.size() == 4 && cfg.blocks.size() == 4, "UNetResNet: 4 widths and 4 block counts, got ",
              cfg.widths.size(), " and ", cfg.blocks.size());
  for (int i = 0; i < 4; ++i)
    COMAC_CHECK(cfg.widths[i] >= 1 && cfg.blocks[i] >= 1, "UNetResNet: stage ", i, " width ", cfg.widths[i],
                " blocks ", cfg.blocks[i]);
  kaiming_fan_out(conv1_, rng);
  register_module("conv1", &conv1_);
  register_module("bn1", &bn1_);
  layers_.resize(4);
  int64_t ci = cfg.widths[0];
  for (int s = 0; s < 4; ++s) {
    for (int64_t b = 0; b < cfg.blocks[s]; ++b) {
      const int64_t stride = (s > 0 && b == 0) ? 2 : 1;
      layers_[s].push_back(std::make_unique<BasicBlock>(ci, cfg.widths[s], stride, rng));
      ci = cfg.widths[s];
      register_module("layer" + std::to_string(s + 1) + "." + std::to_string(b), layers_[s].back().get());
    }
  }
  // Decoder stages, deepest first: up from widths[s] to the skip's width, conv 2 * skip -> skip.
  // The skip of stage s is e_s with widths {w0 (e0), w0 (e1), w1 (e2), w2 (e3)}.
  const int64_t skip[4] = {cfg.widths[0], cfg.widths[0], cfg.widths[1], cfg.widths[2]};
  const int64_t from[4] = {cfg.widths[0], cfg.widths[1], cfg.widths[2], cfg.widths[3]};
  dec_.resize(4);
  for (int s = 3; s >= 0; --s) {
    DecoderStage& d = dec_[s];
    d.up = std::make_unique<ag::ConvTranspose2d>(from[s], skip[s], true, rng);
    d.up_bn = std::make_unique<ag::BatchNorm>(skip[s]);
    d.conv = std::make_unique<ag::Conv2d>(2 * skip[s], skip[s], 3, 1, 1, true, rng);
    if (s > 0) d.conv_bn = std::make_unique<ag::BatchNorm>(skip[s]);
    const std::string p = "dec" + std::to_string(s);
    register_module(p + ".up", d.up.get());
    register_module(p + ".up_bn", d.up_bn.get());
    register_module(p + ".conv", d.conv.get());
    if (d.conv_bn) register_module(p + ".conv_bn", d.conv_bn.get());
  }
}

UNetResNet::LastInputs UNetResNet::forward_to_last(const Tensor& image) {
  COMAC_CHECK(image.dim() == 4 && image.size(0) == 1 && image.size(1) == 3, "UNetResNet: image shape ",
              image.shape().str(), ", expected [1, 3, H, W]");
  COMAC_CHECK(image.size(2) >= 1 && image.size(3) >= 1, "UNetResNet: empty image ", image.shape().str());
  ag::Var x(pad_to_multiple(image, 16), false);
  ag::Var e[4];
  e[0] = bn1_.forward_relu(conv1_.forward(x));
  x = ag::max_pool2d(e[0]);
  for (int s = 0; s < 4; ++s) {
    for (auto& b : layers_[s]) x = b->forward(x);
    if (s >= 2 && cfg_.dropout > 0.0f) x = ag::dropout(x, cfg_.dropout, dropout_rng_, training());
    if (s < 3) e[s + 1] = x;
  }
  for (int s = 3; s >= 1; --s) {
    DecoderStage& d = dec_[s];
    // conv(concat(skip, relu(bn(up(x))))): neither the concatenation nor the BN + ReLU of the
    // transposed conv is ever stored.
    x = d.conv->forward_bn_relu_input(*d.up_bn, d.up->forward(x), e[s]);
    x = d.conv_bn->forward_relu(x);
  }
  return {e[0], dec_[0].up->forward(x)};
}

ag::Var UNetResNet::forward(const Tensor& image) {
  LastInputs in = forward_to_last(image);
  return dec_[0].conv->forward_bn_relu_input(*dec_[0].up_bn, in.up, in.skip);
}

ag::Var UNetResNet::forward_at(const Tensor& image, const IntTensor& pixels) {
  LastInputs in = forward_to_last(image);
  return dec_[0].conv->forward_bn_relu_input_at(*dec_[0].up_bn, in.up, in.skip, pixels);
}

Tensor pad_to_multiple(const Tensor& image, int64_t m) {
  const int64_t C = image.size(1), H = image.size(2), W = image.size(3);
  const int64_t Hp = (H + m - 1) / m * m, Wp = (W + m - 1) / m * m;
  if (Hp == H && Wp == W) return image;
  Tensor out = Tensor::zeros({1, C, Hp, Wp});
  for (int64_t c = 0; c < C; ++c)
    for (int64_t y = 0; y < H; ++y)
      for (int64_t x = 0; x < W; ++x) out.at(0, c, y, x) = image.at(0, c, y, x);
  return out;
}

}  // namespace comac::models
