#include "comac/toy/toy_segmentation.h"

#include <chrono>
#include <cmath>

#include "autograd/nn/batch_norm.h"
#include "autograd/nn/conv2d.h"
#include "autograd/ops/basic.h"
#include "autograd/ops/concat.h"
#include "autograd/ops/gather.h"
#include "autograd/ops/norm.h"
#include "autograd/ops/resize.h"
#include "autograd/ops/softmax.h"
#include "autograd/optim/optimizer.h"
#include "autograd/tape.h"

namespace comac::toy {

ToyBatch make_toy_batch(int64_t batch, int64_t size, Rng& rng) {
  ToyBatch b;
  b.images = Tensor::empty({batch, 3, size, size});
  b.labels = IntTensor::zeros({batch * size * size});
  const int64_t hw = size * size;
  for (int64_t n = 0; n < batch; ++n) {
    float* img = b.images.data() + n * 3 * hw;
    int32_t* lab = b.labels.data() + n * hw;
    for (int64_t i = 0; i < 3 * hw; ++i) img[i] = rng.uniform(0.0f, 0.8f);
    const int shapes = 1 + static_cast<int>(rng.below(3));
    for (int s = 0; s < shapes; ++s) {
      const int cls = 1 + static_cast<int>(rng.below(3));
      const bool disc = rng.uniform() < 0.5f;
      const float r = rng.uniform(4.0f, size / 4.0f);
      const float cy = rng.uniform(r, size - r), cx = rng.uniform(r, size - r);
      for (int64_t y = 0; y < size; ++y)
        for (int64_t x = 0; x < size; ++x) {
          const float dy = y - cy, dx = x - cx;
          const bool inside = disc ? dy * dy + dx * dx <= r * r : std::fabs(dy) <= r && std::fabs(dx) <= r;
          if (!inside) continue;
          lab[y * size + x] = cls;
          for (int c = 0; c < 3; ++c) {
            // The hue channel is bright, the others dim, all with noise as strong as the gap.
            const float base = (c == cls - 1) ? 0.75f : 0.2f;
            img[c * hw + y * size + x] = std::fmin(1.0f, std::fmax(0.0f, base + rng.uniform(-0.25f, 0.25f)));
          }
        }
    }
  }
  return b;
}

namespace {
// conv3x3 -> BN -> ReLU
struct ConvBnRelu : ag::Module {
  ag::Conv2d conv;
  ag::BatchNorm bn;
  ConvBnRelu(int64_t ci, int64_t co, int64_t stride, Rng& rng) : conv(ci, co, 3, stride, 1, false, rng), bn(co) {
    register_module("conv", &conv);
    register_module("bn", &bn);
  }
  ag::Var forward(const ag::Var& x) { return ag::relu(bn.forward(conv.forward(x))); }
};

// A two-level UNet: full resolution 16 channels, half resolution 32, skip concatenation.
struct ToyNet : ag::Module {
  ConvBnRelu enc1, down, enc2, dec;
  ag::Conv2d head;
  explicit ToyNet(Rng& rng)
      : enc1(3, 16, 1, rng), down(16, 32, 2, rng), enc2(32, 32, 1, rng), dec(48, 16, 1, rng),
        head(16, kToyClasses, 1, 1, 0, true, rng) {
    register_module("enc1", &enc1);
    register_module("down", &down);
    register_module("enc2", &enc2);
    register_module("dec", &dec);
    register_module("head", &head);
  }
  ag::Var forward(const ag::Var& x) {
    ag::Var e1 = enc1.forward(x);
    ag::Var e2 = enc2.forward(down.forward(e1));
    ag::Var up = ag::upsample_nearest(e2, 2);
    return head.forward(dec.forward(ag::concat(e1, up)));  // [B, C, H, W]
  }
};

}  // namespace

ToyTrainResult train_toy(const ToyTrainConfig& cfg, const std::function<void(int64_t, double, double)>& progress) {
  Rng rng(cfg.seed), data_rng(cfg.seed * 7919 + 1);
  ToyNet net(rng);
  ag::Adam opt(net.parameters(), {.lr = cfg.lr});
  ToyTrainResult res;
  res.parameters = net.num_parameters();
  auto t0 = std::chrono::steady_clock::now();
  double loss_avg = 0.0;
  for (int64_t step = 1; step <= cfg.steps; ++step) {
    // One image per forward keeps nchw_to_rows in (y, x) order; the batch is accumulated.
    opt.zero_grad();
    double loss_sum = 0.0;
    net.set_norm_mode(ag::NormMode::Train);
    ToyBatch b = make_toy_batch(cfg.batch, cfg.size, data_rng);
    const int64_t hw = cfg.size * cfg.size;
    for (int64_t n = 0; n < cfg.batch; ++n) {
      ag::Var x(b.images.slice(n, n + 1), false);
      IntTensor lab = b.labels.slice(n * hw, (n + 1) * hw);
      ag::Var loss = ag::scale(ag::cross_entropy(ag::nchw_to_rows(net.forward(x)), lab), 1.0f / cfg.batch);
      loss_sum += loss.value()[0];
      ag::tape().backward(loss);
    }
    opt.step();
    loss_avg = step == 1 ? loss_sum : 0.9 * loss_avg + 0.1 * loss_sum;
    if (progress && (step % cfg.log_every == 0 || step == cfg.steps)) {
      double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / step;
      progress(step, loss_avg, ms);
    }
  }
  res.ms_per_step = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() /
                    static_cast<double>(cfg.steps);
  res.final_loss = loss_avg;
  res.steps = cfg.steps;
  // Held-out accuracy: fresh images from another seed, running statistics (eval mode).
  net.set_norm_mode(ag::NormMode::Eval);
  ag::NoGradGuard ng;
  Rng eval_rng(cfg.seed * 104729 + 17);
  int64_t correct = 0, total = 0;
  for (int64_t i = 0; i < cfg.eval_images; ++i) {
    ToyBatch b = make_toy_batch(1, cfg.size, eval_rng);
    ag::Var logits = ag::nchw_to_rows(net.forward(ag::Var(b.images)));
    const int64_t C = kToyClasses;
    for (int64_t p = 0; p < logits.size(0); ++p) {
      const float* row = logits.value().data() + p * C;
      int64_t arg = 0;
      for (int64_t c = 1; c < C; ++c)
        if (row[c] > row[arg]) arg = c;
      correct += arg == b.labels[p];
      total++;
    }
  }
  res.heldout_accuracy = static_cast<double>(correct) / static_cast<double>(total);
  return res;
}

}  // namespace comac::toy
