// Ego poses: poses.txt parsing and its errors, the camera -> LiDAR conjugation on a hand case,
// and, on real KITTI scans, the property poses exist for: consecutive clouds moved into one
// world overlap far better than left where they are (the simulator's frames and the writer:
// test_poses_simulated.cpp, built with the simulator).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "comac/data/geometry/matrix.h"
#include "comac/data/kitti/poses.h"
#include "comac/data/kitti/semantic_kitti.h"
#include "tests/comac/data/pose_overlap.h"
#include "tests/support/error_text.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::data;

TEST(Poses, ParsesTwelveNumbersPerLineAndNamesTheBadLine) {
  auto p = kitti::parse_camera_poses("1 0 0 0.5 0 1 0 0 0 0 1 2\n1 0 0 1 0 1 0 0 0 0 1 4", "p.txt");
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0][3], 0.5);
  EXPECT_EQ(p[1][11], 4.0);
  EXPECT_NE(test::error_text([] { kitti::parse_camera_poses("1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1\n", "p.txt"); })
                .find("poses p.txt:2: 11 numbers"),
            std::string::npos);
  EXPECT_NE(test::error_text([] { kitti::parse_camera_poses("1 0 0 0 0 1 0 0 0 0 x 0\n", "p.txt"); })
                .find("poses p.txt:1: 'x 0' is not a finite number"),
            std::string::npos);
  EXPECT_NE(test::error_text([] { kitti::parse_camera_poses("1 0 0 0 0 1 0 0 0 0 1 0\n\n1 0 0 0 0 1 0 0 0 0 1 0\n", "p.txt"); })
                .find("poses p.txt:2: 0 numbers"),
            std::string::npos);
  EXPECT_NE(test::error_text([] { kitti::parse_camera_poses("1 0 0 0 0 1 0 0 0 0 1 nan\n", "p.txt"); }).find("p.txt:1"),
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
  EXPECT_NE(test::error_text([&] { affine_inverse(flat, "the pose"); }).find("the pose: the 3 x 3 block is singular"),
            std::string::npos);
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
  const double moved = test::pose_overlap(f2, f0, test::relative_pose(f2, f0), 0.3 - 1.73);  // KITTI's LiDAR is 1.73 m up
  const double left = test::pose_overlap(f2, f0, mat44_identity(), 0.3 - 1.73);
  EXPECT_GT(moved, left + 0.1) << "moved " << moved << " left " << left;
}
