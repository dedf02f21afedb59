#include <gtest/gtest.h>

#include "comac/toy/toy_segmentation.h"

#include "tests/support/test_support.h"

using namespace comac;

// End to end through conv2d, batch norm, ReLU, upsampling, concat, cross-entropy and Adam:
// the net must learn the task, not just lower its loss.
TEST(ToyTraining, ReachesNinetyPercentHeldOutPixelAccuracy) {
  toy::ToyTrainConfig cfg;
  cfg.steps = 150;  // about 98% here; 90% leaves room for other seeds and builds
  // Smaller configuration under emulation: 16 x 16 images instead of 32 x 32 (a quarter of the
  // work; the task is the same).
  if (test::under_emulation()) cfg.size = 16;
  toy::ToyTrainResult r = toy::train_toy(cfg);
  EXPECT_GE(r.heldout_accuracy, 0.90) << "loss " << r.final_loss;
}

TEST(ToyTraining, TaskIsNotSolvableByColourAlone) {
  // A per-pixel colour rule (argmax channel if bright, else background) must do clearly
  // worse than the trained net, or the test above would not show spatial learning.
  Rng rng(3);
  toy::ToyBatch b = toy::make_toy_batch(16, 32, rng);
  int64_t correct = 0, hw = 32 * 32;
  for (int64_t n = 0; n < 16; ++n)
    for (int64_t p = 0; p < hw; ++p) {
      const float* img = b.images.data() + n * 3 * hw;
      int best = 0;
      for (int c = 1; c < 3; ++c)
        if (img[c * hw + p] > img[best * hw + p]) best = c;
      int guess = img[best * hw + p] > 0.55f ? best + 1 : 0;
      correct += guess == b.labels[n * hw + p];
    }
  EXPECT_LT(static_cast<double>(correct) / (16 * hw), 0.85);
}
