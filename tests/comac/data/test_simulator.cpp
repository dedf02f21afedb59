// The simulator against independent references: a brute-force ray/triangle intersection for
// what each LiDAR ray hit, the camera's own label and depth images for the projection, and a
// re-render for determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>

#include "comac/data/sim/simulator.h"
#include "tensor/random.h"
#include "tensor/threads.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::data;
using namespace comac::data::sim;

namespace {

SequenceSpec spec_of(const std::string& bench, const std::string& name, const std::string& split = "train") {
  for (auto& s : builtin_stream(bench, split).sequences)
    if (s.name == name) return s;
  throw Error("no sequence " + name);
}

template <class T>
bool same_bytes(const BasicTensor<T>& a, const BasicTensor<T>& b) {
  return a.shape() == b.shape() && std::memcmp(a.data(), b.data(), sizeof(T) * a.numel()) == 0;
}

bool same_frame(const Frame& a, const Frame& b) {
  return same_bytes(a.image, b.image) && same_bytes(a.points, b.points) && same_bytes(a.pixels, b.pixels) &&
         same_bytes(a.labels, b.labels) && same_bytes(a.label_image, b.label_image) && same_bytes(a.depth, b.depth);
}

}  // namespace

TEST(Simulator, SameSeedSameBytesAnyThreadCount) {
  SequenceSpec spec = spec_of("s2s", "04-R-Night");  // every effect: lamps, rain, noise
  spec.frames = 3;
  const int saved = num_threads();
  set_num_threads(2);
  SequenceSimulator a(spec, 96, 64, s2s_classes());
  Frame fa, fa2;
  a.render(2, fa);
  a.render(0, fa2);  // another frame in between must not matter
  a.render(2, fa2);
  set_num_threads(1);
  SequenceSimulator b(spec, 96, 64, s2s_classes());
  Frame fb;
  b.render(2, fb);
  set_num_threads(saved);
  EXPECT_TRUE(same_frame(fa, fa2));
  EXPECT_TRUE(same_frame(fa, fb)) << "1 vs 2 threads";
  SequenceSpec other = spec;
  other.seed += 1;
  SequenceSimulator c(other, 96, 64, s2s_classes());
  Frame fc;
  c.render(2, fc);
  EXPECT_FALSE(same_bytes(fa.image, fc.image));
  EXPECT_GT(fa.num_points(), 1000);
}

TEST(Simulator, FrameHasTheSharedShapesAndRanges) {
  SequenceSpec spec = spec_of("sim-kitti", "train-03");
  spec.frames = 1;
  spec.camera = "kitti";  // the 480 x 302 crop geometry, at a quarter of the size
  SequenceSimulator sim(spec, 120, 76, s2s_classes());
  Frame f;
  sim.render(0, f);
  const int64_t n = f.num_points();
  ASSERT_GT(n, 1000);
  EXPECT_EQ(f.image.shape(), Shape({3, 76, 120}));
  EXPECT_EQ(f.points.shape(), Shape({n, 4}));
  EXPECT_EQ(f.pixels.shape(), Shape({n, 2}));
  EXPECT_EQ(f.labels.shape(), Shape({n}));
  EXPECT_EQ(f.label_image.shape(), Shape({76, 120}));
  for (int64_t i = 0; i < f.image.numel(); ++i) {
    ASSERT_GE(f.image[i], 0.0f);
    ASSERT_LE(f.image[i], 1.0f);
    ASSERT_EQ(std::round(f.image[i] * 255.0f) / 255.0f, f.image[i]) << "8-bit values";
  }
  std::vector<int> seen(kNumClasses, 0);
  for (int64_t i = 0; i < n; ++i) {
    ASSERT_TRUE(f.pixels[2 * i] >= 0 && f.pixels[2 * i] < 76 && f.pixels[2 * i + 1] >= 0 && f.pixels[2 * i + 1] < 120);
    ASSERT_GT(f.points[4 * i], 0.0f);  // in front
    ASSERT_TRUE(f.labels[i] == kIgnore || (f.labels[i] >= 0 && f.labels[i] < kNumClasses));
    if (f.labels[i] >= 0) seen[f.labels[i]]++;
    ASSERT_GE(f.points[4 * i + 3], 0.0f);
    ASSERT_LE(f.points[4 * i + 3], 1.0f);
  }
  EXPECT_GT(seen[3], 100);  // road
  EXPECT_GT(seen[5] + seen[6], 100);  // building or nature
  EXPECT_EQ(f.sequence, "train-03");
}

TEST(Simulator, LidarLabelIsTheClassOfTheSurfaceHitByBruteForce) {
  SequenceSpec spec = spec_of("sim-kitti", "train-01");  // clear day: every return is a surface
  spec.frames = 1;
  spec.camera = "kitti";
  SequenceSimulator sim(spec, 120, 76, s2s_classes());
  Frame f;
  sim.render(0, f);
  const EgoPose p = sim.pose(0);
  const float c = std::cos(p.yaw), s = std::sin(p.yaw);
  const int64_t n = f.num_points();
  ASSERT_GT(n, 500);
  int checked = 0;
  std::vector<int> classes_seen(kNumClasses, 0);
  for (int64_t i = 0; i < n; i += n / 250) {
    const float* q = f.points.data() + 4 * i;
    Vec3 dl = normalize(Vec3(q[0], q[1], q[2]));
    Vec3 dw = rotate_z(dl, c, s);
    Hit ref;
    ASSERT_TRUE(sim.scene().intersect_reference(p.sensor, dw, sim.lidar().min_range, sim.lidar().max_range, &ref))
        << "point " << i << " has no surface behind it";
    const int32_t expected = s2s_classes().map_raw(fine_class_raw_id(sim.scene().part(ref.part).fine));
    EXPECT_EQ(f.labels[i], expected) << "point " << i;
    EXPECT_EQ(f.raw_labels[i], static_cast<int32_t>(fine_class_raw_id(sim.scene().part(ref.part).fine)));
    const float range = length(Vec3(q[0], q[1], q[2]));
    EXPECT_NEAR(range, ref.t, 0.12f) << "range noise is 2 cm";
    if (expected >= 0) classes_seen[expected]++;
    ++checked;
  }
  EXPECT_GE(checked, 200);
  int distinct = 0;
  for (int k : classes_seen) distinct += k > 0;
  EXPECT_GE(distinct, 4) << "the sample covers several classes";
}

TEST(Simulator, EmbreeAgreesWithBruteForceOnCameraRays) {
  SequenceSpec spec = spec_of("s2s", "02-Summer");
  spec.frames = 1;
  SequenceSimulator sim(spec, 64, 40, s2s_classes());
  const EgoPose p = sim.pose(0);
  Rng rng(3);
  for (int k = 0; k < 100; ++k) {
    Vec3 d = normalize(Vec3(1, rng.uniform(-0.6f, 0.6f), rng.uniform(-0.4f, 0.3f)));
    Hit a, b;
    bool ga = sim.scene().intersect(p.sensor, d, 0.05f, 500, &a), gb = sim.scene().intersect_reference(p.sensor, d, 0.05f, 500, &b);
    ASSERT_EQ(ga, gb);
    if (!ga) continue;
    EXPECT_NEAR(a.t, b.t, 1e-3f * b.t + 1e-4f);
    if (std::fabs(a.t - b.t) < 1e-4f) {
      EXPECT_EQ(sim.scene().part(a.part).fine, sim.scene().part(b.part).fine);
    }
  }
}

TEST(Simulator, ProjectionAgreesWithTheCameraLabelImage) {
  // For points the camera sees too (depth agrees) and away from depth edges (parallax between
  // LiDAR and camera), the label image at the point's pixel is the point's label.
  for (const char* name : {"train-02", "val-01"}) {
    SequenceSpec spec = spec_of("sim-kitti", name, name[0] == 't' ? "train" : "val");
    spec.frames = 1;
    SequenceSimulator sim(spec, 620, 188, s2s_classes());  // sim-kitti's own size
    Frame f;
    sim.render(0, f);
    const Mat44& T = sim.calib().velo_to_cam;
    const int64_t H = f.height, W = f.width, n = f.num_points();
    int64_t eligible = 0, agree = 0;
    for (int64_t i = 0; i < n; ++i) {
      if (f.labels[i] < 0) continue;
      const float* q = f.points.data() + 4 * i;
      const double z = T[8] * q[0] + T[9] * q[1] + T[10] * q[2] + T[11];
      const int64_t r = f.pixels[2 * i], c = f.pixels[2 * i + 1];
      const float d = f.depth[r * W + c];
      if (d <= 0 || std::fabs(d - z) > 0.05 * z + 0.15) continue;  // the camera sees something else
      bool edge = false;
      for (int64_t rr = std::max<int64_t>(0, r - 1); rr <= std::min(H - 1, r + 1); ++rr)
        for (int64_t cc = std::max<int64_t>(0, c - 1); cc <= std::min(W - 1, c + 1); ++cc) {
          float e = f.depth[rr * W + cc];
          edge |= e <= 0 || std::fabs(e - d) > 0.05f * d + 0.1f;
        }
      if (edge) continue;
      ++eligible;
      agree += f.label_image[r * W + c] == f.labels[i];
    }
    std::printf("  %s: %lld of %lld points eligible, %.2f %% agree\n", name, static_cast<long long>(eligible),
                static_cast<long long>(n), 100.0 * agree / std::max<int64_t>(eligible, 1));
    EXPECT_GT(eligible, n / 2) << name << ": most points are visible and not at an edge";
    EXPECT_GE(static_cast<double>(agree), 0.95 * eligible) << name << ": " << agree << " of " << eligible;
  }
}

TEST(Simulator, HalvesContinueOneDrive) {
  SequenceSpec first = spec_of("s2w", "D-O-1"), second = spec_of("s2w", "D-O-2");
  first.frames = second.frames = 4;
  SequenceSpec whole = first;
  whole.parts = 1;
  whole.part = 1;
  whole.frames = 8;
  SequenceSimulator a(first, 64, 40, s2w_classes()), b(second, 64, 40, s2w_classes()), w(whole, 64, 40, s2w_classes());
  EXPECT_EQ(a.scene().num_triangles(), b.scene().num_triangles());
  EXPECT_EQ(b.pose(0).sensor.x, w.pose(4).sensor.x);
  EXPECT_EQ(a.pose(3).sensor.x, w.pose(3).sensor.x);
  Frame fb, fw;
  b.render(1, fb);
  w.render(5, fw);
  EXPECT_TRUE(same_bytes(fb.points, fw.points));
  EXPECT_TRUE(same_bytes(fb.image, fw.image));
  EXPECT_EQ(fb.index, 1);
  EXPECT_EQ(fb.sequence, "D-O-2");
}

TEST(Simulator, WarmFrameLoopDoesNotAllocate) {
  SequenceSpec spec = spec_of("s2s", "04-R-Night");
  spec.frames = 4;
  SequenceSimulator sim(spec, 96, 64, s2s_classes());
  Frame f;
  for (int64_t i = 0; i < spec.frames; ++i) sim.render(i, f);  // warm: buffers and pool blocks
  const uint64_t news = test::operator_new_calls();
  const uint64_t os = StoragePool::global().stats().os_allocations;
  for (int64_t i = 0; i < spec.frames; ++i) sim.render(i, f);
  EXPECT_EQ(test::operator_new_calls() - news, 0u);
  EXPECT_EQ(StoragePool::global().stats().os_allocations - os, 0u);
}

TEST(Simulator, LidarOverridesShapeTheSweep) {
  SequenceSpec spec = spec_of("sim-kitti", "train-04");
  spec.frames = 1;
  spec.camera = "kitti";
  spec.lidar_beams = 8;
  spec.lidar_top = -2;
  spec.lidar_bottom = -16;
  spec.lidar_height = 2.0f;
  spec.lidar_range = 30;
  SequenceSimulator sim(spec, 120, 76, s2s_classes());
  ASSERT_EQ(sim.lidar().elevations_deg.size(), 8u);
  EXPECT_EQ(sim.lidar().elevations_deg[7], -16.0f);
  EXPECT_EQ(sim.pose(0).sensor.z, 2.0f);
  Frame f;
  sim.render(0, f);
  ASSERT_GT(f.num_points(), 100);
  for (int64_t i = 0; i < f.num_points(); ++i) {
    const float* q = f.points.data() + 4 * i;
    const float r = length(Vec3(q[0], q[1], q[2]));
    ASSERT_LT(r, 30.2f);
    const float el = std::atan2(q[2], std::sqrt(q[0] * q[0] + q[1] * q[1])) * 180.0f / kPi;
    ASSERT_GT(el, -16.1f);
    ASSERT_LT(el, -1.9f);
  }
}
