#include <gtest/gtest.h>

#include "autograd/ops/basic.h"
#include "autograd/optim/optimizer.h"
#include "autograd/tape.h"
#include "comac/models/net3d.h"
#include "tensor/threads.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::ag;
using comac::models::Net3D;
using comac::models::Net3DConfig;
using comac::models::UNetSCNConfig;

namespace {
// A LiDAR-like toy cloud: a ground plane and a box, ~2 m across at 5 cm voxels.
Tensor toy_cloud(Rng& rng, int64_t n) {
  Tensor p = Tensor::empty({n, 3});
  for (int64_t i = 0; i < n; ++i) {
    const bool box = i % 3 == 0;
    p[i * 3 + 0] = rng.uniform(0.0f, box ? 0.6f : 2.0f);
    p[i * 3 + 1] = rng.uniform(0.0f, box ? 0.6f : 2.0f);
    p[i * 3 + 2] = box ? rng.uniform(0.0f, 0.6f) : rng.uniform(0.0f, 0.04f);
  }
  return p;
}

// The backbone is driven through Net3D, the owner of the voxelization and the maps.
Net3DConfig small_config(int64_t classes = 2) {
  Net3DConfig c;
  c.scn.m = 4;
  c.scn.levels = 4;
  c.classes = classes;
  return c;
}

// Forward + backward of sum(features * R); returns features and every parameter gradient.
std::vector<Tensor> run(Net3D& net, const Tensor& pts, uint64_t seed = 9) {
  net.zero_grad();
  Var f = net.forward(pts).features;
  Rng rng(seed);
  Tensor r = test::random_tensor(f.shape(), rng);
  tape().backward(sum(mul(f, Var(r))));
  std::vector<Tensor> out{f.value().clone()};
  for (auto& np : net.named_parameters()) out.push_back(np.param->grad().clone());
  return out;
}
}  // namespace

TEST(UNetSCN, ShapesParametersAndStructure) {
  Rng rng(1);
  Net3DConfig c;  // xMUDA: m 16, 7 levels
  c.classes = 10;
  Net3D net(c, rng);
  // Count by hand: input conv, then per level a: pre block BN(a) + SubM a->a; unless last,
  // BN(a), Conv a->b, BN(b), Deconv b->a, post block BN(2a) + SubM 2a->a; output BN; head.
  int64_t expect = 27 * 1 * 16;
  for (int l = 0; l < 7; ++l) {
    const int64_t a = 16 * (l + 1), b = a + 16;
    expect += 2 * a + 27 * a * a;
    if (l < 6) expect += 2 * a + 8 * a * b + 2 * b + 8 * b * a + 4 * a + 27 * 2 * a * a;
  }
  expect += 2 * 16 + 16 * 10 + 10;
  EXPECT_EQ(net.num_parameters(), expect);
  Tensor pts = toy_cloud(rng, 3000);
  models::NetOutput o = net.forward(pts);
  EXPECT_EQ(o.features.shape(), (Shape{3000, 16}));
  EXPECT_EQ(o.logits.shape(), (Shape{3000, 10}));
  for (int l = 0; l < 7; ++l) EXPECT_EQ(net.maps().builds(l).subm, 1) << "level " << l;
  EXPECT_GT(net.maps().build_ms(), 0.0);  // the cost table's kernel-map stage
  tape().reset();
}

TEST(UNetSCN, OneAndTwoThreadsAgreeAndRerunsAreBitwise) {
  Rng rng(2);
  Net3D net(small_config(), rng);
  Tensor pts = toy_cloud(rng, 2500);
  set_num_threads(1);
  auto one = run(net, pts);
  set_num_threads(2);
  auto two = run(net, pts), again = run(net, pts);
  ASSERT_EQ(one.size(), two.size());
  for (size_t i = 0; i < one.size(); ++i) {
    EXPECT_TRUE(test::bitwise_equal(two[i], again[i])) << "tensor " << i << " differs between two runs";
    EXPECT_LE(test::max_scaled_error(one[i], two[i], 1e-6, 1e-5), 1.0) << "tensor " << i << ": 1 vs 2 threads";
  }
}

TEST(UNetSCN, PermutedPointsGivePermutedFeaturesBitForBit) {
  Rng rng(3);
  Net3D net(small_config(), rng);
  net.set_norm_mode(NormMode::BatchStats);  // running statistics stay put between the two runs
  const int64_t n = 2000;
  Tensor pts = toy_cloud(rng, n), perm_pts = Tensor::empty({n, 3});
  std::vector<int64_t> perm(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) perm[static_cast<size_t>(i)] = i;
  for (int64_t i = n - 1; i > 0; --i) std::swap(perm[static_cast<size_t>(i)], perm[rng.below(static_cast<uint64_t>(i + 1))]);
  for (int64_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) perm_pts[i * 3 + a] = pts[perm[static_cast<size_t>(i)] * 3 + a];
  NoGradGuard ng;
  Tensor a = net.forward(pts).features.value().clone(), b = net.forward(perm_pts).features.value().clone();
  const int64_t C = a.size(1);
  for (int64_t i = 0; i < n; ++i)
    ASSERT_EQ(std::memcmp(b.data() + i * C, a.data() + perm[static_cast<size_t>(i)] * C, sizeof(float) * C), 0)
        << "point " << i;
}

// A teacher and its student on one frame's cloud: the student's forward on the voxels and
// maps the teacher built (forward_on_frame_of) gives, bit for bit, the features and gradients
// of the same network voxelising and building its maps itself; the student builds none, over
// two frames (the second on the buffers the two nets traded). A different tensor of the same
// points, or a donor whose frame was already taken, is an ordinary forward.
TEST(UNetSCN, StudentOnTheTeachersVoxelsAndMapsMatchesItsOwn) {
  Rng rt(7), rs(8), rf(8);
  Net3D teacher(small_config(), rt), student(small_config(), rs), fresh(small_config(), rf);
  Rng rng(9);
  Tensor frames[2] = {toy_cloud(rng, 2500), toy_cloud(rng, 2300)}, other = toy_cloud(rng, 2000);
  auto step = [](Net3D& net, Net3D* donor, const Tensor& pts) {
    net.zero_grad();
    Var f = donor ? net.forward_on_frame_of(*donor, pts).features : net.forward(pts).features;
    Rng r(11);
    tape().backward(sum(mul(f, Var(test::random_tensor(f.shape(), r)))));
    std::vector<Tensor> out{f.value().clone()};
    for (auto& np : net.named_parameters()) out.push_back(np.param->grad().clone());
    return out;
  };
  auto expect_same = [](const std::vector<Tensor>& a, const std::vector<Tensor>& b, const char* what) {
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(test::bitwise_equal(a[i], b[i])) << what << ": tensor " << i;
  };
  for (const Tensor& pts : frames) {
    {
      NoGradGuard ng;
      teacher.forward(other);  // a view first, as CoMAC's teacher does, then the raw cloud
      teacher.forward(pts);
    }
    expect_same(step(student, &teacher, pts), step(fresh, nullptr, pts), "shared maps");
  }
  for (int l = 0; l < 4; ++l) EXPECT_EQ(student.maps().builds(l).subm, 0) << "level " << l;
  // The donor's frame went to the student: asking again builds afresh, and so does a copy.
  expect_same(step(student, &teacher, frames[1]), step(fresh, nullptr, frames[1]), "taken donor");
  EXPECT_EQ(student.maps().builds(0).subm, 1);
  {
    NoGradGuard ng;
    teacher.forward(frames[0]);
  }
  expect_same(step(student, &teacher, frames[0].clone()), step(fresh, nullptr, frames[0]), "another tensor");
  EXPECT_EQ(student.maps().builds(0).subm, 2);
}

TEST(UNetSCN, WarmFrameLoopAllocatesNothing) {
  Rng rng(4);
  Net3D net(small_config(), rng);
  Adam opt(net.parameters());
  Tensor frames[2] = {toy_cloud(rng, 2500), toy_cloud(rng, 2400)};
  auto step = [&](const Tensor& pts) {
    opt.zero_grad();
    Var f = net.forward(pts).features;
    tape().backward(mean(mul(f, f)));
    opt.step();
  };
  for (int warm = 0; warm < 3; ++warm) step(frames[warm % 2]);
  const uint64_t news = test::operator_new_calls();
  const uint64_t os = StoragePool::global().stats().os_allocations;
  step(frames[1]);
  step(frames[0]);
  EXPECT_EQ(test::operator_new_calls() - news, 0u) << "operator new in a warm frame";
  // Five frames, forward and backward: every map built once per frame and level.
  for (int l = 0; l < 4; ++l) {
    EXPECT_EQ(net.maps().builds(l).subm, 5) << "level " << l;
    if (l < 3) {
      EXPECT_EQ(net.maps().builds(l).down, 5) << "level " << l;
    }
  }
  EXPECT_EQ(StoragePool::global().stats().os_allocations - os, 0u) << "pool blocks taken from the system";
}

TEST(UNetSCN, TrainingStepsLowerALoss) {
  Rng rng(5);
  Net3D net(small_config(2), rng);
  Adam opt(net.parameters(), {.lr = 1e-2f});
  Tensor pts = toy_cloud(rng, 1500);
  Tensor target = Tensor::empty({1500, 2});  // regress "is on the box" from geometry alone
  for (int64_t i = 0; i < 1500; ++i) target[i * 2] = pts[i * 3 + 2] > 0.05f ? 1.0f : 0.0f, target[i * 2 + 1] = 0.5f;
  double first = 0, last = 0;
  for (int it = 0; it < 15; ++it) {
    opt.zero_grad();
    Var d = sub(net.forward(pts).logits, Var(target));
    Var loss = mean(mul(d, d));
    if (it == 0) first = loss.value()[0];
    last = loss.value()[0];
    tape().backward(loss);
    opt.step();
  }
  EXPECT_LT(last, 0.5 * first);
}

// One empty-cloud rule in every path: no points (with or without the tape, an offset, the
// second head) give [0, F] / [0, C]; no point inside the extent gives zero features and the
// heads' bias (the backbone never runs); a lone far point is counted and gets zero features; a bad shape is an error,
// and so is the backbone on an empty voxelization (only Net3D voxelises).
TEST(UNetSCN, EmptyAndOutOfExtentCloudsThroughTheOwner) {
  Rng rng(6);
  Net3DConfig c = small_config(3);
  c.dual_head = true;
  Net3D net(c, rng);
  const float offset[3] = {1, 2, 3};
  for (bool grad : {true, false})
    for (const float* off : {static_cast<const float*>(nullptr), offset}) {
      std::unique_ptr<NoGradGuard> ng(grad ? nullptr : new NoGradGuard);
      models::NetOutput e = net.forward(Tensor::empty({0, 3}), off);
      EXPECT_EQ(e.features.shape(), (Shape{0, 4}));
      EXPECT_EQ(e.logits.shape(), (Shape{0, 3}));
      EXPECT_EQ(e.logits2.shape(), (Shape{0, 3}));
      EXPECT_EQ(net.last_voxels(), 0);
      EXPECT_EQ(net.voxelization().num_points, 0);
    }
  EXPECT_THROW(net.forward(Tensor::empty({5, 2})), Error);
  const float away[3] = {1e6f, 0, 0};  // an offset that puts every point beyond the extent
  models::NetOutput z = net.forward(toy_cloud(rng, 7), away);
  EXPECT_EQ(net.last_out_of_extent(), 7);
  EXPECT_EQ(net.last_voxels(), 0);
  ASSERT_EQ(z.logits.shape(), (Shape{7, 3}));
  Tensor bias;
  for (auto& np : net.named_parameters())
    if (np.name == "head.bias") bias = np.param->value();
  ASSERT_TRUE(bias.defined());
  for (int64_t i = 0; i < z.features.numel(); ++i) EXPECT_EQ(z.features.value()[i], 0.0f);
  for (int64_t i = 0; i < 7; ++i)
    for (int64_t k = 0; k < 3; ++k) EXPECT_EQ(z.logits.value()[i * 3 + k], bias[k]);
  Tensor far = toy_cloud(rng, 100);
  far[0] = 1000.0f;  // 20,000 voxels from the others: dropped and counted
  Var f = net.forward(far).features;
  EXPECT_EQ(net.last_out_of_extent(), 1);
  for (int64_t k = 0; k < f.size(1); ++k) EXPECT_EQ(f.value()[k], 0.0f);
  sparse::Voxelization none;
  EXPECT_THROW(net.backbone().forward(Var(Tensor::full({0, 1}, 1.0f)), none, net.maps()), Error);
  tape().reset();
}
