// A small synthetic 2D segmentation task and a small conv net for it: the engine's
// end-to-end smoke test (`comac train-toy` and a unit test run the same code).
//
// Task: 32x32 images of coloured noise; 1-3 filled shapes (discs and boxes) are pasted on,
// each in a hue family (red, green or blue) with per-pixel noise. The class of a pixel is
// the hue family of the shape covering it (0 = background). The background noise takes any
// colour, so a single pixel is ambiguous and the net must use its neighbourhood.
#pragma once
#include <cstdint>
#include <functional>
#include <string>

#include "tensor/random.h"
#include "tensor/tensor.h"

namespace comac::toy {

constexpr int kToyClasses = 4;

struct ToyBatch {
  Tensor images;     // [B, 3, H, W] in [0, 1]
  IntTensor labels;  // [B * H * W], pixel order (b, y, x)
};

ToyBatch make_toy_batch(int64_t batch, int64_t size, Rng& rng);

struct ToyTrainConfig {
  int64_t steps = 300, batch = 4, size = 32, eval_images = 32;
  float lr = 3e-3f;
  uint64_t seed = 1;
  int64_t log_every = 25;
};

struct ToyTrainResult {
  double heldout_accuracy = 0.0;  // pixel accuracy on fresh images
  double final_loss = 0.0;
  double ms_per_step = 0.0;
  int64_t steps = 0;
  int64_t parameters = 0;
};

// Trains with Adam; calls progress(step, loss, ms_per_step) every log_every steps.
ToyTrainResult train_toy(const ToyTrainConfig& cfg,
                         const std::function<void(int64_t, double, double)>& progress = nullptr);

}  // namespace comac::toy
