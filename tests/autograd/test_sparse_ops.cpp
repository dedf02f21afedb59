#include <gtest/gtest.h>

#include <algorithm>

#include "autograd/gradcheck.h"
#include "autograd/nn/sparse.h"
#include "autograd/ops/basic.h"
#include "autograd/ops/sparse.h"
#include "autograd/tape.h"
#include "tensor/threads.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::ag;
using namespace comac::sparse;

namespace {
// A small random frame: unique sorted keys of a 6x5x4 box at ~35% (so every kind has pairs).
KeyTensor random_keys(Rng& rng, double density = 0.35) {
  std::vector<uint64_t> k;
  for (int x = -2; x < 4; ++x)
    for (int y = 0; y < 5; ++y)
      for (int z = -1; z < 3; ++z)
        if (rng.uniform_double() < density) k.push_back(pack_key(0, x, y, z));
  KeyTensor t = KeyTensor::empty({static_cast<int64_t>(k.size())});
  std::copy(k.begin(), k.end(), t.data());
  return t;
}
}  // namespace

TEST(SparseGradcheck, SubmanifoldConv) {
  Rng rng(51);
  MapCache maps;
  maps.reset(random_keys(rng));
  const int64_t N = maps.num_sites(0);
  ASSERT_GT(maps.subm(0).half_pairs(), 5);
  auto f = [&](const std::vector<Var>& v) { return subm_conv3d({v[0], 0, &maps}, v[1]).features; };
  GradcheckResult r = gradcheck(f, {test::random_tensor({N, 3}, rng), test::random_tensor({27, 3, 2}, rng)});
  EXPECT_TRUE(r.ok) << r.worst;
}

TEST(SparseGradcheck, DownAndUpConvs) {
  Rng rng(52);
  MapCache maps;
  maps.reset(random_keys(rng));
  const int64_t N0 = maps.num_sites(0), N1 = maps.num_sites(1);
  auto down = [&](const std::vector<Var>& v) { return sparse_conv3d({v[0], 0, &maps}, v[1]).features; };
  GradcheckResult r = gradcheck(down, {test::random_tensor({N0, 3}, rng), test::random_tensor({8, 3, 4}, rng)});
  EXPECT_TRUE(r.ok) << "down: " << r.worst;
  auto up = [&](const std::vector<Var>& v) { return sparse_deconv3d({v[0], 1, &maps}, v[1]).features; };
  r = gradcheck(up, {test::random_tensor({N1, 4}, rng), test::random_tensor({8, 4, 3}, rng)});
  EXPECT_TRUE(r.ok) << "up: " << r.worst;
}

TEST(SparseGradcheck, InputOutputAndJoin) {
  Rng rng(53);
  Tensor pts = Tensor::empty({40, 3});
  for (int64_t i = 0; i < 40; ++i)
    for (int a = 0; a < 3; ++a) pts[i * 3 + a] = rng.uniform(0.0f, 0.2f);  // 4x4x4 voxels: shared voxels
  Voxelization vox;
  CoordHashTable table;
  voxelize(vox, table, pts.data(), 40, 3);
  MapCache maps;
  maps.reset(vox.keys);
  ASSERT_LT(vox.num_voxels, 40);
  auto f = [&](const std::vector<Var>& v) {
    SparseTensor x = sparse_input(v[0], vox, maps);
    SparseTensor j = join_features(x, x.with_features(v[1]));
    return sparse_output(j, vox);
  };
  GradcheckResult r =
      gradcheck(f, {test::random_tensor({40, 2}, rng), test::random_tensor({vox.num_voxels, 3}, rng)});
  EXPECT_TRUE(r.ok) << r.worst;
}

TEST(SparseOps, ZeroSitesForwardAndBackwardAreValidEmpty) {
  MapCache maps;
  maps.reset(KeyTensor::empty({0}));
  Rng rng(54);
  Var x(Tensor::empty({0, 4}), true);
  SubmanifoldConv3d subm(4, 6, rng);
  SparseConv3d down(6, 8, rng);
  SparseDeconv3d up(8, 6, rng);
  SparseTensor y = up.forward(down.forward(subm.forward({x, 0, &maps})));
  EXPECT_EQ(y.features.shape(), (Shape{0, 6}));
  EXPECT_EQ(y.level, 0);
  tape().backward(sum(y.features));
  EXPECT_EQ(x.grad().shape(), (Shape{0, 4}));
  for (Parameter* p : {&subm.weight, &down.weight, &up.weight})
    for (int64_t i = 0; i < p->value().numel(); ++i) ASSERT_EQ(p->grad()[i], 0.0f);
}

TEST(SparseOps, MisuseIsAClearError) {
  Rng rng(55);
  MapCache maps;
  maps.reset(random_keys(rng));
  const int64_t N = maps.num_sites(0);
  Var w27(Tensor::zeros({27, 3, 2})), w8(Tensor::zeros({8, 3, 2}));
  EXPECT_THROW(subm_conv3d({Var(Tensor::zeros({N + 1, 3})), 0, &maps}, w27), Error) << "rows != sites";
  EXPECT_THROW(subm_conv3d({Var(Tensor::zeros({N, 4})), 0, &maps}, w27), Error) << "channels != weight";
  EXPECT_THROW(subm_conv3d({Var(Tensor::zeros({N, 3})), 0, &maps}, w8), Error) << "kernel volume";
  EXPECT_THROW(sparse_deconv3d({Var(Tensor::zeros({N, 3})), 0, &maps}, w8), Error) << "no finer level";
  EXPECT_THROW(subm_conv3d({Var(Tensor::zeros({N, 3})), 0, nullptr}, w27), Error);
  // An input layer on a cache that holds other sites (same count) is caught.
  float pts[] = {0, 0, 0, 1, 1, 1};
  Voxelization vox;
  CoordHashTable t;
  voxelize(vox, t, pts, 2, 3);
  MapCache other;
  KeyTensor k = vox.keys.clone();
  k[1] += 1;
  other.reset(k);
  EXPECT_THROW(sparse_input(Var(Tensor::full({2, 1}, 1.0f)), vox, other), Error);
  other.reset(vox.keys.clone());
  EXPECT_NO_THROW(sparse_input(Var(Tensor::full({2, 1}, 1.0f)), vox, other));
}

TEST(SparseModules, InitialisationIsHeNormalOverTheKernelFanIn) {
  Rng rng(56);
  SubmanifoldConv3d c(32, 64, rng);
  const Tensor& w = c.weight.value();
  EXPECT_EQ(w.shape(), (Shape{27, 32, 64}));
  double s = 0, s2 = 0;
  for (int64_t i = 0; i < w.numel(); ++i) s += w[i], s2 += double(w[i]) * w[i];
  const double mean = s / w.numel(), sd = std::sqrt(s2 / w.numel() - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.01);
  EXPECT_NEAR(sd, std::sqrt(2.0 / (32 * 27)), 0.003);
}
