// Ego poses of the simulator's frames: each carries its drive, and consecutive clouds moved into
// one world overlap far better than left where they are (or moved by poses one step off); the
// SemanticKITTI writer's poses.txt read back, and its errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "comac/data/geometry/matrix.h"
#include "comac/data/kitti/semantic_kitti.h"
#include "comac/data/sim/simulator.h"
#include "tests/comac/data/pose_overlap.h"
#include "tests/support/error_text.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::data;
using comac::test::error_text;
using comac::test::pose_overlap;
using comac::test::relative_pose;

namespace {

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

}  // namespace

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
  const double moved = pose_overlap(f1, f0, relative_pose(f1, f0), ground);
  const double left = pose_overlap(f1, f0, mat44_identity(), ground);
  EXPECT_GT(moved, left + 0.05) << "moved " << moved << " left " << left;
  for (double dx : {-0.8, 0.8}) {  // the pose beats poses one step off it
    Mat44 off = relative_pose(f1, f0);
    off[3] += dx;
    EXPECT_GT(moved, pose_overlap(f1, f0, off, ground) + 0.05) << dx;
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
  EXPECT_NE(error_text([&] { kitti::SemanticKittiSequence again(dir, s2s_classes()); })
                .find("poses " + dir + "/poses.txt: 1 lines for the 2 frames"),
            std::string::npos);
  // Out of order with a pose: the writer refuses rather than misnumber poses.txt.
  Frame late = f[1];
  late.sequence = "other";
  EXPECT_NE(error_text([&] { w.write(late, simulator.calib(), s2s_classes()); }).find("written in order from 0"),
            std::string::npos);
  // No poses.txt: frames say they have none.
  std::filesystem::remove(dir + "/poses.txt");
  kitti::SemanticKittiSequence none(dir, s2s_classes());
  none.load(0, back);
  EXPECT_FALSE(back.has_pose);
}
