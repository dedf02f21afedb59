#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "sparse_conv/voxelize.h"
#include "tests/sparse_conv/sparse_test_util.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::sparse;

namespace {
Tensor random_cloud(Rng& rng, int64_t n, float extent_m) {
  Tensor p = Tensor::empty({n, 4});
  for (int64_t i = 0; i < n; ++i) {
    p[i * 4 + 0] = rng.uniform(-extent_m, extent_m);
    p[i * 4 + 1] = rng.uniform(-extent_m, extent_m);
    p[i * 4 + 2] = rng.uniform(-2.0f, 1.0f);
    p[i * 4 + 3] = rng.uniform();
  }
  return p;
}
}  // namespace

TEST(Voxelize, MatchesABruteForceGrouping) {
  Rng rng(41);
  Tensor p = random_cloud(rng, 3000, 1.0f);  // 40 x 40 x 60 voxels: many shared voxels
  for (int i = 0; i < 200; ++i)                 // exact duplicates of earlier points
    for (int a = 0; a < 4; ++a) p[(2800 + i) * 4 + a] = p[i * 4 + a];
  Voxelization v;
  CoordHashTable t;
  VoxelizeOptions opt;
  opt.offset[2] = 3.0f;
  voxelize(v, t, p.data(), 3000, 4, opt);
  // Brute force: the same arithmetic (double), std::map grouping.
  double lo[3] = {INFINITY, INFINITY, INFINITY};
  for (int64_t i = 0; i < 3000; ++i)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[i * 4 + a] * 20.0);
  std::map<test::C4, std::vector<int32_t>> groups;
  for (int32_t i = 0; i < 3000; ++i) {
    test::C4 c{0, 0, 0, 0};
    for (int a = 0; a < 3; ++a) c[a + 1] = static_cast<int32_t>(std::floor(p[i * 4 + a] * 20.0 - lo[a] + opt.offset[a]));
    groups[c].push_back(i);
  }
  ASSERT_EQ(v.num_voxels, static_cast<int64_t>(groups.size()));
  EXPECT_EQ(v.out_of_extent, 0);
  int64_t k = 0;
  for (auto& [c, pts] : groups) {
    EXPECT_EQ(unpack_key(v.keys[k]), (Coord{c[0], c[1], c[2], c[3]}));
    ASSERT_EQ(v.voxel_start[k + 1] - v.voxel_start[k], static_cast<int32_t>(pts.size()));
    for (size_t j = 0; j < pts.size(); ++j) {
      EXPECT_EQ(v.voxel_points[v.voxel_start[k] + static_cast<int64_t>(j)], pts[j]);
      EXPECT_EQ(v.point_voxel[pts[j]], k);
    }
    EXPECT_EQ(t.find(v.keys[k]), k) << "the table is left holding key -> voxel";
    k++;
  }
  EXPECT_EQ(t.size(), v.num_voxels);
}

TEST(Voxelize, TheMinimumPointIsNeverOutOfExtent) {
  // p * scale - min(p * scale) must be >= 0 exactly, even where a fused multiply-subtract
  // would leave -1e-7 (a float product rounded in the minimum, exact in the difference).
  Rng rng(44);
  for (int trial = 0; trial < 200; ++trial) {
    Tensor p = random_cloud(rng, 64, 3.0f);
    Voxelization v;
    CoordHashTable t;
    voxelize(v, t, p.data(), 64, 4);
    ASSERT_EQ(v.out_of_extent, 0) << "trial " << trial;
  }
}

TEST(Voxelize, OutOfExtentPointsAreCountedDroppedOrRejectedNeverWrapped) {
  // Along x: 0 m, 10 m and 300 m; at 5 cm, 300 m is voxel 6000 >= 4096.
  float pts[] = {0, 0, 0, 10, 0, 0, 300, 0, 0, 204.79f, 0, 0};
  Voxelization v;
  CoordHashTable t;
  voxelize(v, t, pts, 4, 3);
  EXPECT_EQ(v.out_of_extent, 1);
  EXPECT_EQ(v.num_voxels, 3);
  EXPECT_EQ(v.point_voxel[2], -1);
  EXPECT_EQ(unpack_key(v.keys[2]).x, 4095) << "204.79 m is the last voxel of the extent";
  Tensor vox = Tensor::full({3, 1}, 7.0f), out = Tensor::empty({4, 1});
  devoxelize_forward(out.data(), vox.data(), v, 1);
  EXPECT_EQ(out[2], 0.0f) << "a dropped point gets a zero row";
  VoxelizeOptions strict;
  strict.out_of_extent = OutOfExtent::Error;
  EXPECT_THROW(voxelize(v, t, pts, 4, 3, strict), Error);
  float nan_pts[] = {0, 0, 0, NAN, 1, 1};
  EXPECT_THROW(voxelize(v, t, nan_pts, 2, 3), Error);
  VoxelizeOptions bad;
  bad.scale = 0;
  EXPECT_THROW(voxelize(v, t, pts, 4, 3, bad), Error);
}

TEST(Voxelize, MeanAndDevoxelizeKernelsAgainstHandSums) {
  Rng rng(42);
  Tensor p = random_cloud(rng, 500, 0.3f);
  Voxelization v;
  CoordHashTable t;
  voxelize(v, t, p.data(), 500, 4);
  const int64_t C = 3;
  Tensor f = test::random_tensor({500, C}, rng), vox = Tensor::empty({v.num_voxels, C});
  voxel_mean_forward(vox.data(), f.data(), v, C);
  std::vector<double> sum(static_cast<size_t>(v.num_voxels * C), 0.0), cnt(static_cast<size_t>(v.num_voxels), 0.0);
  for (int64_t i = 0; i < 500; ++i) {
    cnt[static_cast<size_t>(v.point_voxel[i])] += 1;
    for (int64_t c = 0; c < C; ++c) sum[static_cast<size_t>(v.point_voxel[i] * C + c)] += f[i * C + c];
  }
  for (int64_t k = 0; k < v.num_voxels; ++k)
    for (int64_t c = 0; c < C; ++c) EXPECT_NEAR(vox[k * C + c], sum[static_cast<size_t>(k * C + c)] / cnt[static_cast<size_t>(k)], 1e-5);
  // Backward of the mean: g / count; devoxelize backward: sums over the voxel's points.
  Tensor g = test::random_tensor({v.num_voxels, C}, rng), df = Tensor::zeros({500, C});
  voxel_mean_backward(df.data(), g.data(), v, C);
  for (int64_t i = 0; i < 500; ++i)
    EXPECT_NEAR(df[i * C], g[v.point_voxel[i] * C] / cnt[static_cast<size_t>(v.point_voxel[i])], 1e-6);
  Tensor dout = test::random_tensor({500, C}, rng), dv = Tensor::zeros({v.num_voxels, C});
  devoxelize_backward(dv.data(), dout.data(), v, C);
  std::vector<double> s2(static_cast<size_t>(v.num_voxels * C), 0.0);
  for (int64_t i = 0; i < 500; ++i)
    for (int64_t c = 0; c < C; ++c) s2[static_cast<size_t>(v.point_voxel[i] * C + c)] += dout[i * C + c];
  for (int64_t k = 0; k < v.num_voxels * C; ++k) EXPECT_NEAR(dv[k], s2[static_cast<size_t>(k)], 1e-5);
}

TEST(Voxelize, PermutedPointsGiveTheSameVoxelsAndMeansBitForBit) {
  Rng rng(43);
  const int64_t n = 2000, C = 4;
  Tensor p = random_cloud(rng, n, 0.2f);  // dense: many voxels with 3+ points
  Tensor f = test::random_tensor({n, C}, rng);
  std::vector<int64_t> perm(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) perm[static_cast<size_t>(i)] = i;
  for (int64_t i = n - 1; i > 0; --i) std::swap(perm[static_cast<size_t>(i)], perm[rng.below(static_cast<uint64_t>(i + 1))]);
  Tensor pp = Tensor::empty({n, 4}), fp = Tensor::empty({n, C});
  for (int64_t i = 0; i < n; ++i) {
    for (int a = 0; a < 4; ++a) pp[i * 4 + a] = p[perm[static_cast<size_t>(i)] * 4 + a];
    for (int64_t c = 0; c < C; ++c) fp[i * C + c] = f[perm[static_cast<size_t>(i)] * C + c];
  }
  Voxelization a, b;
  CoordHashTable t;
  voxelize(a, t, p.data(), n, 4);
  voxelize(b, t, pp.data(), n, 4);
  ASSERT_EQ(a.num_voxels, b.num_voxels);
  int64_t crowded = 0;
  for (int64_t k = 0; k < a.num_voxels; ++k) {
    ASSERT_EQ(a.keys[k], b.keys[k]);
    crowded += a.voxel_start[k + 1] - a.voxel_start[k] >= 3;
  }
  EXPECT_GT(crowded, 10) << "the test needs voxels whose sum order matters";
  Tensor va = Tensor::empty({a.num_voxels, C}), vb = Tensor::empty({b.num_voxels, C});
  voxel_mean_forward(va.data(), f.data(), a, C);
  voxel_mean_forward(vb.data(), fp.data(), b, C);
  EXPECT_TRUE(test::bitwise_equal(va, vb));
}

TEST(Voxelize, ZeroPoints) {
  Voxelization v;
  CoordHashTable t;
  voxelize(v, t, nullptr, 0, 3);
  EXPECT_EQ(v.num_voxels, 0);
  EXPECT_EQ(v.keys.numel(), 0);
}
