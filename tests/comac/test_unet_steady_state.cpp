// The 2D network's frame loop allocates nothing once warm: a narrow UNetResNet on a 64x64 image
// (its first levels take the Winograd paths, the deep ones im2col), teacher forward (no grad)
// and student step (forward, gather, linear head, backward, Adam), with the thread arenas
// reset between frames as a frame loop does. Counted with the malloc interposer, so Eigen and
// the C++ runtime are included; libgomp's own calls are counted apart and reported (it
// allocates a small team record for each parallel region entered with one thread: every
// region at 1 thread, those whose if-clause is false at 2), not asserted. And the frame's
// results are the same bits at 1 and 2 threads.
#include <gtest/gtest.h>

#include "autograd/nn/linear.h"
#include "autograd/ops/basic.h"
#include "autograd/ops/gather.h"
#include "autograd/optim/optimizer.h"
#include "autograd/tape.h"
#include "comac/models/unet_resnet.h"
#include "kernels/conv2d.h"
#include "tensor/arena.h"
#include "tensor/threads.h"
#include "tests/support/test_support.h"

using namespace comac;

TEST(UNetResNetSteadyState, WarmFramesMakeNoMalloc) {
  if (!test::malloc_counter_active()) GTEST_SKIP() << "malloc counting is off under AddressSanitizer";
  // The first level must take the Winograd path, or the test would not cover it.
  ASSERT_EQ(kernels::conv2d_auto_algo(
                {.N = 1, .Ci = 16, .H = 64, .W = 64, .Co = 16, .Kh = 3, .Kw = 3, .pad_h = 1, .pad_w = 1}, {}),
            kernels::ConvAlgo::Winograd4);
  Rng rng(1);
  models::UNetResNet net({{16, 32, 64, 128}, {1, 1, 1, 1}, 0.4f}, rng);
  ag::Linear head(16, 5, rng);
  net.set_norm_mode(ag::NormMode::BatchStats);
  std::vector<ag::Parameter*> params = net.parameters();
  for (ag::Parameter* p : head.parameters()) params.push_back(p);
  ag::Adam adam(params, {.lr = 1e-4f});
  Tensor image = test::random_tensor({1, 3, 64, 64}, rng, 0.0f, 1.0f);
  IntTensor pixels = IntTensor::empty({300, 2});
  for (int64_t i = 0; i < 600; ++i) pixels[i] = static_cast<int32_t>(rng.below(64));
  auto frame = [&] {
    {
      ag::NoGradGuard ng;
      net.set_training(false);
      ag::Var teacher = net.forward(image);
    }
    net.set_training(true);
    ag::Var loss = ag::mean(head.forward(ag::gather_pixels(net.forward(image), pixels)));
    ag::tape().backward(loss);
    EXPECT_TRUE(adam.step());
    adam.zero_grad();
    reset_thread_arenas();
  };
  test::malloc_counter_ignore_library("libgomp");
  for (int threads : {1, 2}) {
    const int prev = num_threads();
    set_num_threads(threads);
    for (int i = 0; i < 3; ++i) frame();
    const uint64_t before = test::malloc_calls(), gomp = test::ignored_malloc_calls();
    frame();
    frame();
    EXPECT_EQ(test::malloc_calls() - before, 0u) << "at " << threads << " threads";
    RecordProperty("libgomp_team_mallocs_per_frame_at_" + std::to_string(threads) + "_threads",
                   std::to_string((test::ignored_malloc_calls() - gomp) / 2));
    set_num_threads(prev);
  }
}

// The same frame at 1 and 2 threads gives the same bits: features, every parameter gradient.
TEST(UNetResNetSteadyState, BitIdenticalAtOneAndTwoThreads) {
  Rng rng(2);
  models::UNetResNet net({{16, 32, 64, 128}, {1, 1, 1, 1}, 0.4f}, rng);
  net.set_norm_mode(ag::NormMode::BatchStats);
  net.set_training(false);  // no dropout draws: the two runs see the same network
  Tensor image = test::random_tensor({1, 3, 64, 80}, rng, 0.0f, 1.0f);
  auto run = [&](int threads) {
    const int prev = num_threads();
    set_num_threads(threads);
    net.zero_grad();
    ag::Var f = net.forward(image);
    Tensor seed = Tensor::empty(f.shape());
    for (int64_t i = 0; i < seed.numel(); ++i) seed[i] = static_cast<float>((i * 7919) % 13) - 6.0f;
    ag::tape().backward(f, seed);
    std::vector<Tensor> out{f.value().clone()};
    for (ag::Parameter* p : net.parameters()) out.push_back(p->grad().clone());
    set_num_threads(prev);
    return out;
  };
  const std::vector<Tensor> one = run(1), two = run(2);
  ASSERT_EQ(one.size(), two.size());
  for (size_t i = 0; i < one.size(); ++i) EXPECT_TRUE(test::bitwise_equal(one[i], two[i])) << "output " << i;
}
