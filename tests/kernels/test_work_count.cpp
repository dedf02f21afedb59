// The roofline's counts of the dense kernels (tensor/work_counter.h) against hand counts from
// the shapes: 2 FLOPs per multiply-add, a convolution's taps counted over the padded window as
// PyTorch's FlopCounterMode does (the bias's adds not counted); bytes as the inputs read once
// and the outputs written once. The count is the entry point's, whichever algorithm runs and
// whatever it calls (a conv's GEMMs are not counted again); counting never changes the bits.
#include <gtest/gtest.h>

#include "kernels/batch_norm.h"
#include "kernels/comac/centroid_weight.h"
#include "kernels/comac/fusion.h"
#include "kernels/conv2d.h"
#include "kernels/gemm.h"
#include "kernels/pool.h"
#include "kernels/softmax.h"
#include "tensor/work_counter.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::kernels;

namespace {

template <class F>
work::Work counted(F&& f) {
  work::Work w;
  work::Sink s(w);
  f();
  return w;
}

Conv2dShape conv_shape(int64_t ci, int64_t hw, int64_t co, int64_t stride) {
  Conv2dShape s;
  s.N = 1, s.Ci = ci, s.H = s.W = hw, s.Co = co, s.Kh = s.Kw = 3;
  s.stride_h = s.stride_w = stride, s.pad_h = s.pad_w = 1;
  return s;
}

}  // namespace

TEST(WorkCount, GemmByHand) {
  Rng rng(1);
  const Tensor a = test::random_tensor({3, 7}, rng), b = test::random_tensor({7, 5}, rng);
  Tensor c = Tensor::zeros({3, 5});
  // 3 x 5 outputs of 7 multiply-adds: 105 multiply-adds, 210 FLOPs; A 21, B 35, C 15 floats.
  EXPECT_EQ(counted([&] { gemm(c.data(), a.data(), b.data(), {.M = 3, .N = 5, .K = 7}); }).flops, 210);
  EXPECT_EQ(counted([&] { gemm(c.data(), a.data(), b.data(), {.M = 3, .N = 5, .K = 7}); }).bytes, 4 * (21 + 35 + 15));
  // All of a GEMM's FLOPs are in its contraction (FlopCounterMode's mm: 2 M N K).
  EXPECT_EQ(counted([&] { gemm(c.data(), a.data(), b.data(), {.M = 3, .N = 5, .K = 7}); }).contraction_flops, 210);
  // beta = 1 reads C too.
  EXPECT_EQ(counted([&] { gemm(c.data(), a.data(), b.data(), {.M = 3, .N = 5, .K = 7, .beta = 1.0f}); }).bytes,
            4 * (21 + 35 + 30));
}

TEST(WorkCount, Conv2dByHandWhicheverAlgorithm) {
  // 3 -> 4 channels, 8 x 8, 3x3, stride 1, pad 1: 64 output pixels x 4 channels, each 3 x 9 = 27
  // multiply-adds: 6912, so 13824 FLOPs. Bytes: x 192 + w 108 + b 4 + y 256 = 560 floats.
  const Conv2dShape s = conv_shape(3, 8, 4, 1);
  Rng rng(2);
  const Tensor x = test::random_tensor({1, 3, 8, 8}, rng), w = test::random_tensor({4, 3, 3, 3}, rng),
               b = test::random_tensor({4}, rng);
  Tensor y = Tensor::empty({1, 4, 8, 8});
  for (ConvAlgo algo : {ConvAlgo::Im2col, ConvAlgo::Direct, ConvAlgo::Winograd4, ConvAlgo::Reference}) {
    SCOPED_TRACE(conv_algo_name(algo));
    const work::Work f = counted([&] { conv2d_forward(y.data(), {.x = x.data()}, w.data(), b.data(), s, algo); });
    EXPECT_EQ(f.flops, 13824);
    EXPECT_EQ(f.contraction_flops, 13824);  // the bias's adds are not counted
    EXPECT_EQ(f.bytes, 4 * 560);
  }
  // The gradients: the same multiply-adds each; dx (192) and dw (108), db (4) accumulated.
  Tensor dy = test::random_tensor({1, 4, 8, 8}, rng), dx = Tensor::zeros({1, 3, 8, 8}), dw = Tensor::zeros({4, 3, 3, 3}),
         db = Tensor::zeros({4});
  const work::Work gi = counted([&] { conv2d_backward_input({.x = dx.data()}, dy.data(), w.data(), {.x = x.data()}, s); });
  EXPECT_EQ(gi.flops, 13824);
  EXPECT_EQ(gi.bytes, 4 * (256 + 108 + 2 * 192));
  const work::Work gw =
      counted([&] { conv2d_backward_weight(dw.data(), db.data(), dy.data(), {.x = x.data()}, s); });
  EXPECT_EQ(gw.flops, 13824);
  EXPECT_EQ(gw.bytes, 4 * (256 + 192 + 2 * 108 + 2 * 4));
}

TEST(WorkCount, StridedConvAndPixelList) {
  // 2 -> 5 channels, 9 x 9, stride 2, pad 1: a 5 x 5 output, 25 pixels x 5 channels x 18.
  const Conv2dShape s = conv_shape(2, 9, 5, 2);
  Rng rng(3);
  const Tensor x = test::random_tensor({1, 2, 9, 9}, rng), w = test::random_tensor({5, 2, 3, 3}, rng);
  Tensor y = Tensor::empty({1, 5, 5, 5});
  EXPECT_EQ(counted([&] { conv2d_forward(y.data(), {.x = x.data()}, w.data(), nullptr, s); }).flops, 2 * 25 * 5 * 18);
  // At three pixels of a stride-1 map: 3 outputs x 5 channels x 18, the pixels' (row, col)
  // read; x 162, w 90, y 15 floats.
  const Conv2dShape s1 = conv_shape(2, 9, 5, 1);
  const int32_t rc[6] = {0, 0, 4, 4, 8, 3};
  Tensor yp = Tensor::empty({3, 5});
  const work::Work p = counted([&] {
    conv2d_forward(yp.data(), {.x = x.data(), .pixels = ConvPixels{rc, 3}}, w.data(), nullptr, s1);
  });
  EXPECT_EQ(p.flops, 2 * 3 * 5 * 18);
  EXPECT_EQ(p.bytes, 4 * (162 + 90 + 15) + 4 * 6);
  // With a fused BN + ReLU pre-op on the input: 3 FLOPs per input value (162) on top, which are
  // element work, not the contraction's.
  const float scale[2] = {0.5f, 2.0f}, shift[2] = {0.1f, -0.2f};
  const work::Work q = counted([&] {
    conv2d_forward(y.data(), {.x = x.data(), .preop = BnReluPreop{scale, shift}}, w.data(), nullptr, s);
  });
  EXPECT_EQ(q.flops, 2 * 25 * 5 * 18 + 3 * 162);
  EXPECT_EQ(q.contraction_flops, 2 * 25 * 5 * 18);
}

TEST(WorkCount, ElementKernelsByHand) {
  Rng rng(4);
  // Batch norm statistics over [2, 3, 4]: 24 values, an add and a multiply-add each (72);
  // x read, mean and var (3 each) written.
  const Tensor x = test::random_tensor({2, 3, 4}, rng);
  float mean[3], var[3];
  const work::Work bn = counted([&] { batch_norm_stats(mean, var, x.data(), {2, 3, 4}); });
  EXPECT_EQ(bn.flops, 72);
  EXPECT_EQ(bn.contraction_flops, 0);  // element work only
  EXPECT_EQ(bn.bytes, 4 * (24 + 6));
  // Softmax over [3, 4]: a max, a subtract, an exp, an add and a scale per value (60); z read,
  // p written.
  const Tensor z = test::random_tensor({3, 4}, rng);
  Tensor p = Tensor::empty({3, 4});
  const work::Work sm = counted([&] { softmax_forward(p.data(), z.data(), 3, 4); });
  EXPECT_EQ(sm.flops, 60);
  EXPECT_EQ(sm.bytes, 4 * 24);
  // Max pooling 3x3, stride 2, pad 1 of [1, 2, 4, 4]: 2 x 2 outputs per plane, 8 in all, 9
  // compares each; x 32 read, y and argmax 8 each written.
  const Tensor xi = test::random_tensor({1, 2, 4, 4}, rng);
  Tensor yp = Tensor::empty({1, 2, 2, 2});
  IntTensor am = IntTensor::empty({1, 2, 2, 2});
  PoolDims d;
  d.C = 2, d.H = d.W = 4;
  const work::Work pool = counted([&] { max_pool2d_forward(yp.data(), am.data(), xi.data(), d); });
  EXPECT_EQ(pool.flops, 72);
  EXPECT_EQ(pool.bytes, 4 * (32 + 16));
}

TEST(WorkCount, ComacKernelsByHand) {
  // xMPF over 2 points x 3 classes: per point a + b and two divides (3), per class two
  // multiplies and an add (3): 2 x (3 + 9) = 24. p2d, p3d, p_xm 6 floats each, w2d, w3d 2.
  const float p2[6] = {0.6f, 0.3f, 0.1f, 0.2f, 0.5f, 0.3f}, p3[6] = {0.2f, 0.7f, 0.1f, 0.1f, 0.8f, 0.1f};
  const float w2[2] = {0.5f, 0.2f}, w3[2] = {0.25f, 0.6f};
  float out[6];
  const work::Work xm = counted([&] { xmpf_fuse(out, p2, w2, p3, w3, 2, 3, false); });
  EXPECT_EQ(xm.flops, 24);
  EXPECT_EQ(xm.bytes, 4 * 22);
  // The centroid weight of 4 points, 3 features, 2 classes: the 8 dot products of 3
  // multiply-adds (48), per logit a max, a subtract, a divide, an exp and an add (40), a divide
  // per point (4): 92, its inner GEMM not counted again. z 12, centroids 6, classes 4, w 4.
  Rng rng(5);
  const Tensor zf = test::random_tensor({4, 3}, rng), c = test::random_tensor({2, 3}, rng);
  const int32_t cls[4] = {0, 1, 1, 0};
  float wout[4];
  const work::Work cw = counted([&] { centroid_weight_forward(wout, zf.data(), c.data(), cls, 4, 3, 2); });
  EXPECT_EQ(cw.flops, 92);
  EXPECT_EQ(cw.contraction_flops, 48);  // the dot products
  EXPECT_EQ(cw.bytes, 4 * 26);
}

TEST(WorkCount, NothingWithoutASinkAndTheSameBits) {
  const Conv2dShape s = conv_shape(16, 12, 16, 1);
  Rng rng(6);
  const Tensor x = test::random_tensor({1, 16, 12, 12}, rng), w = test::random_tensor({16, 16, 3, 3}, rng);
  Tensor a = Tensor::empty({1, 16, 12, 12}), b = Tensor::empty({1, 16, 12, 12});
  conv2d_forward(a.data(), {.x = x.data()}, w.data(), nullptr, s);
  EXPECT_FALSE(work::counting());
  const work::Work f = counted([&] { conv2d_forward(b.data(), {.x = x.data()}, w.data(), nullptr, s); });
  EXPECT_TRUE(test::bitwise_equal(a, b));
  EXPECT_EQ(f.flops, 2 * 144 * 16 * 16 * 9);
  // Sinks nest: the inner one takes what runs while it is open, then the outer one again.
  work::Work outer, inner;
  {
    work::Sink so(outer);
    softmax_forward(b.data(), x.data(), 4, 4);
    {
      work::Sink si(inner);
      softmax_forward(b.data(), x.data(), 2, 4);
    }
    softmax_forward(b.data(), x.data(), 1, 4);
  }
  EXPECT_EQ(outer.flops, 5 * (16 + 4));
  EXPECT_EQ(inner.flops, 5 * 8);
}
