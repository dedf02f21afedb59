// The roofline's count of a whole 2D network forward against a hand count of its layers'
// multiply-adds (the layer list of comac/models/unet_resnet.h, written out here): the
// contraction FLOPs must be exactly the convolutions', the transposed convolutions', the last
// conv's at the pixel list and the head's; the element work (BN, ReLU, pooling, concat) comes
// on top and is a small share.
#include <gtest/gtest.h>

#include "autograd/tape.h"
#include "comac/models/net2d.h"
#include "tensor/random.h"
#include "tensor/work_counter.h"
#include "tests/support/test_support.h"

using namespace comac;

namespace {

int64_t conv(int64_t ci, int64_t co, int64_t k, int64_t h, int64_t w) { return 2 * ci * co * k * k * h * w; }
int64_t halve(int64_t v) { return (v - 1) / 2 + 1; }  // stride 2, the output of a pad-1 3x3 or 1x1

// Contraction FLOPs of Net2D::forward on an H x W image with n pixels.
int64_t hand_count(const models::Net2DConfig& c, int64_t H, int64_t W, int64_t n) {
  const auto& wd = c.unet.widths;
  int64_t h = (H + 15) / 16 * 16, w = (W + 15) / 16 * 16;  // padded to the encoder's stride
  int64_t f = conv(3, wd[0], 7, h, w);                     // the 7x7 stem, stride 1
  h = halve(h), w = halve(w);                               // max-pool 3x3/2
  int64_t hs[4], ws[4], ci = wd[0];
  for (int s = 0; s < 4; ++s) {
    if (s > 0) h = halve(h), w = halve(w);
    for (int64_t b = 0; b < c.unet.blocks[s]; ++b) {
      f += conv(ci, wd[s], 3, h, w) + conv(wd[s], wd[s], 3, h, w);
      if (ci != wd[s] || (s > 0 && b == 0)) f += conv(ci, wd[s], 1, h, w);  // the downsample branch
      ci = wd[s];
    }
    hs[s] = h, ws[s] = w;
  }
  // Decoder: level s's ConvT 2x2/2 from the deeper map, then a 3x3 conv on [skip, up]; the
  // shallowest conv (to the stem's resolution) only at the n pixels.
  const int64_t skip[4] = {wd[0], wd[0], wd[1], wd[2]}, from[4] = {wd[0], wd[1], wd[2], wd[3]};
  for (int s = 3; s >= 0; --s) {
    f += 2 * from[s] * skip[s] * 4 * hs[s] * ws[s];
    if (s > 0) f += conv(2 * skip[s], skip[s], 3, hs[s - 1], ws[s - 1]);
    else f += conv(2 * skip[0], skip[0], 3, 1, n);
  }
  return f + 2 * n * wd[0] * c.classes;  // the linear head at the points
}

TEST(Net2DWorkCount, ContractionsAreTheLayersMultiplyAdds) {
  for (const auto& [widths, blocks, H, W] :
       {std::tuple<std::vector<int64_t>, std::vector<int64_t>, int64_t, int64_t>{{8, 16, 24, 32}, {1, 1, 1, 1}, 37, 50},
        {{8, 8, 16, 16}, {2, 1, 2, 1}, 48, 64}}) {
    models::Net2DConfig cfg;
    cfg.unet.widths = widths;
    cfg.unet.blocks = blocks;
    Rng rng(7);
    models::Net2D net(cfg, rng);
    net.set_training(false);
    const Tensor image = test::random_tensor({3, H, W}, rng, 0, 1);
    const int64_t n = 29;
    IntTensor px = IntTensor::empty({n, 2});
    for (int64_t i = 0; i < n; ++i) {
      px.data()[2 * i] = static_cast<int32_t>((i * 7) % H);
      px.data()[2 * i + 1] = static_cast<int32_t>((i * 13) % W);
    }
    work::Work w;
    {
      ag::NoGradGuard ng;
      work::Sink s(w);
      net.forward(image, px);
    }
    SCOPED_TRACE(testing::Message() << H << " x " << W << ", widths " << widths[0] << ".." << widths[3]);
    EXPECT_EQ(w.contraction_flops, hand_count(cfg, H, W, n));
    EXPECT_GT(w.flops, w.contraction_flops);          // BN, ReLU, pooling on top
    EXPECT_LT(w.flops, w.contraction_flops * 11 / 10);  // ... a small share of them
  }
}

}  // namespace
