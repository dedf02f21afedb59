#include <gtest/gtest.h>

#include "autograd/ops/basic.h"
#include "autograd/ops/concat.h"
#include "autograd/ops/dropout.h"
#include "autograd/ops/gather.h"
#include "autograd/ops/pool.h"
#include "autograd/ops/resize.h"
#include "autograd/ops/softmax.h"
#include "autograd/tape.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::ag;

// One warm pass through every op of this family, forward and backward, allocates nothing:
// outputs and saved tensors come from the storage pool, scratch from the thread arenas,
// backward closures from the pool.
TEST(MiscOpsSteadyState, WarmForwardBackwardAllocatesNothing) {
  Rng data(1);
  Tensor xt = test::random_tensor({1, 8, 40, 60}, data);
  Tensor q = Tensor::full({600, 8}, 0.125f);
  IntTensor labels = IntTensor::empty({600}), pix = IntTensor::empty({500, 2});
  for (int i = 0; i < 600; ++i) labels[i] = i % 9 == 0 ? -100 : i % 8;
  for (int i = 0; i < 500; ++i) {
    pix[2 * i] = static_cast<int32_t>(data.below(40));
    pix[2 * i + 1] = static_cast<int32_t>(data.below(60));
  }
  Rng rng(2);
  Var x(xt, true);
  auto step = [&]() {
    Var p = max_pool2d(x);                                   // [1, 8, 20, 30]
    Var u = resize_bilinear(p, 40, 60);                      // [1, 8, 40, 60]
    Var n = upsample_nearest(p, 2);                          // [1, 8, 40, 60]
    Var c = concat(dropout(u, 0.3f, rng), n);                // [1, 16, 40, 60]
    Var rows = nchw_to_rows(resize_nearest(c, 20, 30));      // [600, 16]
    Var z = gather_pixels(c, pix);                           // [500, 16]
    Var logits8 = nchw_to_rows(p);                           // [600, 8]
    Var loss = add(add(cross_entropy(logits8, labels), soft_cross_entropy(logits8, q)),
                   add(add(entropy_mean(logits8), kl_div(q, logits8)), add(mean(rows), mean(log_softmax(z)))));
    loss = add(loss, mean(softmax(z)));
    tape().backward(loss);
    x.zero_grad();
  };
  step();
  step();
  const uint64_t before = test::operator_new_calls();
  step();
  EXPECT_EQ(test::operator_new_calls() - before, 0u);
}
