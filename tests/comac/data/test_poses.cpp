// Ego poses: poses.txt parsing and its errors, the camera -> LiDAR conjugation on a hand case,
// the writer / reader round trip, and, on simulated and real frames, the property poses exist
// for: consecutive clouds moved into one world overlap far better than left where they are.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <fstream>
#include <unordered_set>

#include "comac/data/geometry/matrix.h"
#include "comac/data/kitti/poses.h"
#include "comac/data/kitti/semantic_kitti.h"
#include "comac/data/sim/simulator.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::data;

namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// Share of b's points above the ground (z > min_z in its LiDAR frame: flat ground looks the same
// from anywhere along the road) that, moved by `b_to_a`, land in a 0.2 m voxel holding one of
// a's points.
double overlap(const Frame& a, const Frame& b, const Mat44& b_to_a, double min_z) {
  auto key = [](double x, double y, double z) {
    auto q = [](double v) { return static_cast<int64_t>(std::floor(v / 0.2)) & 0x1fffff; };
    return (q(x) << 42) | (q(y) << 21) | q(z);
  };
  std::unordered_set<int64_t> occupied;
  for (int64_t i = 0; i < a.num_points(); ++i)
    occupied.insert(key(a.points[4 * i], a.points[4 * i + 1], a.points[4 * i + 2]));
  int64_t hit = 0, above = 0;
  for (int64_t i = 0; i < b.num_points(); ++i) {
    const double p[3] = {b.points[4 * i], b.points[4 * i + 1], b.points[4 * i + 2]};
    if (p[2] <= min_z) continue;
    ++above;
    double q[3];
    for (int r = 0; r < 3; ++r) q[r] = b_to_a[4 * r] * p[0] + b_to_a[4 * r + 1] * p[1] + b_to_a[4 * r + 2] * p[2] + b_to_a[4 * r + 3];
    hit += occupied.count(key(q[0], q[1], q[2]));
  }
  return static_cast<double>(hit) / static_cast<double>(above);
}

// s2s's 02-Summer cut to `frames`.
SequenceSpec summer(int64_t frames) {
  for (auto& s : builtin_stream("s2s").sequences)
    if (s.name == "02-Summer") {
      SequenceSpec spec = s;
      spec.frames = frames;
      return spec;
    }
  throw Error("no 02-Summer in s2s");
}

Mat44 relative(const Frame& to, const Frame& from) {
  return mul44(affine_inverse(to.pose, "test"), from.pose);
}

}  // namespace

TEST(Poses, ParsesTwelveNumbersPerLineAndNamesTheBadLine) {
  auto p = kitti::parse_camera_poses("1 0 0 0.5 0 1 0 0 0 0 1 2\n1 0 0 1 0 1 0 0 0 0 1 4", "p.txt");
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0][3], 0.5);
  EXPECT_EQ(p[1][11], 4.0);
  EXPECT_NE(error_of([] { kitti::parse_camera_poses("1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1\n", "p.txt"); })
                .find("poses p.txt:2: 11 numbers"),
            std::string::npos);
  EXPECT_NE(error_of([] { kitti::parse_camera_poses("1 0 0 0 0 1 0 0 0 0 x 0\n", "p.txt"); })
                .find("poses p.txt:1: 'x 0' is not a finite number"),
            std::string::npos);
  EXPECT_NE(error_of([] { kitti::parse_camera_poses("1 0 0 0 0 1 0 0 0 0 1 0\n\n1 0 0 0 0 1 0 0 0 0 1 0\n", "p.txt"); })
                .find("poses p.txt:2: 0 numbers"),
            std::string::npos);
  EXPECT_NE(error_of([] { kitti::parse_camera_poses("1 0 0 0 0 1 0 0 0 0 1 nan\n", "p.txt"); }).find("p.txt:1"),
            std::string::npos);
}

// KITTI's axes: camera x = -LiDAR y, camera y = -LiDAR z, camera z = LiDAR x. A camera that
// moved 2 m along its z moved the LiDAR 2 m along its x (worked by hand).
TEST(Poses, CameraPoseConjugatedByTrIsTheLidarPose) {
  const Mat44 tr = {0, -1, 0, 0.1, 0, 0, -1, -0.2, 1, 0, 0, 0.3, 0, 0, 0, 1};
  const Mat34 cam = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 2};
  const Mat44 lidar = kitti::lidar_pose(cam, tr);
  const Mat44 expected = {1, 0, 0, 2, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  for (int i = 0; i < 16; ++i) EXPECT_NEAR(lidar[i], expected[i], 1e-12) << i;
  const Mat34 back = kitti::camera_pose(lidar, tr);
  for (int i = 0; i < 12; ++i) EXPECT_NEAR(back[i], cam[i], 1e-12) << i;
}

TEST(Poses, AffineInverseUndoesAndRejectsSingular) {
  const Mat44 m = {0.6, -0.8, 0, 3, 0.8, 0.6, 0, -1, 0, 0, 2, 5, 0, 0, 0, 1};
  const Mat44 id = mul44(m, affine_inverse(m, "m"));
  for (int i = 0; i < 16; ++i) EXPECT_NEAR(id[i], i % 5 == 0 ? 1.0 : 0.0, 1e-12) << i;
  const Mat44 flat = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1};
  EXPECT_NE(error_of([&] { affine_inverse(flat, "the pose"); }).find("the pose: the 3 x 3 block is singular"),
            std::string::npos);
}

TEST(Poses, SimulatedFramesCarryTheirDriveAndCloudsMeetInTheWorld) {
  const SequenceSpec spec = summer(3);
  sim::SequenceSimulator simulator(spec, 96, 64, s2s_classes());
  Frame f0, f1;
  simulator.render(0, f0);
  simulator.render(1, f1);
  ASSERT_TRUE(f0.has_pose && f1.has_pose);
  // The ego drives `step` metres along x per frame with the LiDAR at its height.
  EXPECT_NEAR(f1.pose[3] - f0.pose[3], spec.step, 1e-4);
  EXPECT_NEAR(f0.pose[11], simulator.lidar().height, 1e-6);
  const double ground = 0.3 - simulator.lidar().height;
  const double moved = overlap(f1, f0, relative(f1, f0), ground);
  const double left = overlap(f1, f0, mat44_identity(), ground);
  EXPECT_GT(moved, left + 0.05) << "moved " << moved << " left " << left;
  for (double dx : {-0.8, 0.8}) {  // the pose beats poses one step off it
    Mat44 off = relative(f1, f0);
    off[3] += dx;
    EXPECT_GT(moved, overlap(f1, f0, off, ground) + 0.05) << dx;
  }
}

TEST(Poses, WriterAndReaderRoundTripAndShortPosesFileIsAnError) {
  const SequenceSpec spec = summer(2);
  sim::SequenceSimulator simulator(spec, 64, 40, s2s_classes());
  const std::string root = test::temp_dir("poses-writer");
  kitti::SemanticKittiWriter w(root);
  Frame f[2];
  for (int i = 0; i < 2; ++i) {
    simulator.render(i, f[i]);
    w.write(f[i], simulator.calib(), s2s_classes());
  }
  const std::string dir = w.sequence_dir(spec.name);
  kitti::SemanticKittiSequence seq(dir, s2s_classes());
  Frame back;
  seq.load(1, back);
  ASSERT_TRUE(back.has_pose);
  for (int i = 0; i < 16; ++i) EXPECT_NEAR(back.pose[i], f[1].pose[i], 1e-9) << i;
  // One line short: the reader names the file and the counts.
  std::ofstream(dir + "/poses.txt") << "1 0 0 0 0 1 0 0 0 0 1 0\n";
  EXPECT_NE(error_of([&] { kitti::SemanticKittiSequence again(dir, s2s_classes()); })
                .find("poses " + dir + "/poses.txt: 1 lines for the 2 frames"),
            std::string::npos);
  // Out of order with a pose: the writer refuses rather than misnumber poses.txt.
  Frame late = f[1];
  late.sequence = "other";
  EXPECT_NE(error_of([&] { w.write(late, simulator.calib(), s2s_classes()); }).find("written in order from 0"),
            std::string::npos);
  // No poses.txt: frames say they have none.
  std::filesystem::remove(dir + "/poses.txt");
  kitti::SemanticKittiSequence none(dir, s2s_classes());
  none.load(0, back);
  EXPECT_FALSE(back.has_pose);
}

TEST(Poses, RealKittiScansMeetInTheWorld) {
  const std::string d = test::shared_data_dir();
  const std::string dir = d.empty() ? "" : d + "/semantickitti-seq00/sequences/00";
  if (dir.empty() || !std::filesystem::is_directory(dir)) GTEST_SKIP() << "shared sample data not found";
  kitti::SemanticKittiSequence seq(dir, s2s_classes(), "00", kitti::ImageSize{});
  Frame f0, f2;
  seq.load(0, f0);
  seq.load(2, f2);
  ASSERT_TRUE(f0.has_pose && f2.has_pose);
  const double moved = overlap(f2, f0, relative(f2, f0), 0.3 - 1.73);  // KITTI's LiDAR is 1.73 m up
  const double left = overlap(f2, f0, mat44_identity(), 0.3 - 1.73);
  EXPECT_GT(moved, left + 0.1) << "moved " << moved << " left " << left;
}
