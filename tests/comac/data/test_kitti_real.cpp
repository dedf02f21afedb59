// Real KITTI / SemanticKITTI frames from ../shared/data (their licences keep them out of the
// repository; the tests skip with a message when the folder is absent).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include "comac/data/kitti/calib.h"
#include "comac/data/kitti/kitti_object.h"
#include "comac/data/kitti/scan_files.h"
#include "comac/data/kitti/semantic_kitti.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::data;

namespace {

std::string seq00() {
  std::string d = test::shared_data_dir();
  return d.empty() ? "" : d + "/semantickitti-seq00/sequences/00";
}
std::string object_root() {
  std::string d = test::shared_data_dir();
  return d.empty() ? "" : d + "/kitti-object";
}

#define REQUIRE_DIR(dir)                                                                         \
  if ((dir).empty() || !std::filesystem::is_directory(dir))                                      \
  GTEST_SKIP() << "shared sample data not found (set COMAC_SHARED_DATA or run from the repo so " \
                  "that ../shared/data exists)"

// The projection written out plainly, from the calib file's numbers (independent of the reader).
struct Expected {
  std::vector<int64_t> index;
  std::vector<int32_t> row, col;
};
Expected project_naive(const Tensor& scan, const Mat34& P, int64_t H, int64_t W) {
  Expected e;
  for (int64_t i = 0; i < scan.size(0); ++i) {
    double x = scan[4 * i], y = scan[4 * i + 1], z = scan[4 * i + 2];
    if (x <= 0) continue;
    double h[3];
    for (int r = 0; r < 3; ++r) h[r] = P[4 * r] * x + P[4 * r + 1] * y + P[4 * r + 2] * z + P[4 * r + 3];
    double u = h[0] / h[2], v = h[1] / h[2];
    if (u > 0 && u < W && v > 0 && v < H) {
      e.index.push_back(i);
      e.row.push_back(static_cast<int32_t>(std::floor(v)));
      e.col.push_back(static_cast<int32_t>(std::floor(u)));
    }
  }
  return e;
}

}  // namespace

TEST(SemanticKittiReal, PointCountsOfTheThreeScans) {
  REQUIRE_DIR(seq00());
  const int64_t expected[3] = {124668, 124605, 124478};
  for (int k = 0; k < 3; ++k) {
    Tensor scan = kitti::read_velodyne(seq00() + "/velodyne/" + kitti::frame_file(k, "bin"));
    EXPECT_EQ(scan.size(0), expected[k]) << "scan " << k;
    auto labels = kitti::read_labels(seq00() + "/labels/" + kitti::frame_file(k, "label"), scan.size(0));
    EXPECT_EQ(static_cast<int64_t>(labels.size()), expected[k]);
  }
}

TEST(SemanticKittiReal, FrameInViewLabelsAndProjection) {
  REQUIRE_DIR(seq00());
  kitti::SemanticKittiSequence seq(seq00(), s2s_classes());
  ASSERT_EQ(seq.num_frames(), 3);
  Frame f;
  seq.load(0, f);
  EXPECT_FALSE(f.image.defined());  // no image_2 for these scans
  EXPECT_EQ(f.height, 376);
  EXPECT_EQ(f.width, 1241);
  const int64_t n = f.num_points();
  EXPECT_GT(n, 17000);  // "about 19k points of frame 000000 fall inside the image"
  EXPECT_LT(n, 21000);
  // Against the naive projection of the raw scan with P2 * [Tr; 0 0 0 1] from the file.
  Tensor scan = kitti::read_velodyne(seq00() + "/velodyne/000000.bin");
  kitti::CalibFile cf = kitti::CalibFile::read(seq00() + "/calib.txt");
  auto p2 = cf.get("P2", 12), tr = cf.get("Tr", 12);
  Mat34 P{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) {
      double s = 0;
      for (int k = 0; k < 3; ++k) s += p2[4 * r + k] * tr[4 * k + c];
      if (c == 3) s += p2[4 * r + 3];
      P[4 * r + c] = s;
    }
  Expected e = project_naive(scan, P, 376, 1241);
  ASSERT_EQ(static_cast<int64_t>(e.index.size()), n);
  for (int64_t i = 0; i < n; ++i) {
    ASSERT_EQ(f.pixels[2 * i], e.row[i]) << "point " << i;
    ASSERT_EQ(f.pixels[2 * i + 1], e.col[i]) << "point " << i;
    ASSERT_EQ(f.points[4 * i], scan[4 * e.index[i]]);
  }
  // Labels: raw ids of SemanticKITTI's table only, classes in range, the expected classes there.
  const std::set<int32_t> known = {0,  1,  10, 11, 13, 15, 16, 18, 20, 30, 31, 32,  40,  44,  48,  49,  50,
                                   51, 52, 60, 70, 71, 72, 80, 81, 99, 252, 253, 254, 255, 256, 257, 258, 259};
  std::vector<int> count(kNumClasses, 0);
  for (int64_t i = 0; i < n; ++i) {
    ASSERT_TRUE(known.count(f.raw_labels[i])) << "raw id " << f.raw_labels[i];
    ASSERT_TRUE(f.labels[i] == kIgnore || (f.labels[i] >= 0 && f.labels[i] < kNumClasses));
    ASSERT_EQ(f.labels[i], s2s_classes().map_raw(f.raw_labels[i]));
    if (f.labels[i] >= 0) count[f.labels[i]]++;
  }
  for (int c : {0, 3, 4, 5, 6}) EXPECT_GT(count[c], 100) << s2s_classes().names[c];  // car, road, sidewalk, building, nature
  // Points in view are in front of the car and the nearest ground is low in the image.
  int64_t low_rows = 0, ground = 0;
  for (int64_t i = 0; i < n; ++i)
    if (f.points[4 * i + 2] < -1.4f && f.points[4 * i] < 15) {
      ++ground;
      low_rows += f.pixels[2 * i] > 376 / 2;
    }
  EXPECT_GT(ground, 500);
  EXPECT_GT(low_rows, 0.95 * ground);
}

TEST(SemanticKittiReal, TheSameScanUnderBothClassSets) {
  REQUIRE_DIR(seq00());
  kitti::SemanticKittiSequence a(seq00(), s2s_classes()), b(seq00(), s2w_classes());
  Frame fa, fb;
  a.load(2, fa);
  b.load(2, fb);
  ASSERT_EQ(fa.num_points(), fb.num_points());
  int64_t fences = 0, trunks = 0;
  for (int64_t i = 0; i < fa.num_points(); ++i) {
    if (fa.raw_labels[i] == 51) {
      ++fences;
      EXPECT_EQ(fa.labels[i], 8);
      EXPECT_EQ(fb.labels[i], kIgnore);
    }
    if (fa.raw_labels[i] == 71) {
      ++trunks;
      EXPECT_EQ(fa.labels[i], 6);
      EXPECT_EQ(fb.labels[i], 8);
    }
  }
  EXPECT_GT(fences + trunks, 0);
}

TEST(KittiObjectReal, FramesWithTheirImages) {
  REQUIRE_DIR(object_root());
  const int64_t sizes[3][2] = {{370, 1224}, {375, 1242}, {375, 1242}};
  for (int k = 0; k < 3; ++k) {
    Frame f;
    Calib calib;
    kitti::load_kitti_object_frame(object_root(), k, f, &calib);
    ASSERT_EQ(f.image.shape(), Shape({3, sizes[k][0], sizes[k][1]})) << "frame " << k;
    double mean = 0;
    for (int64_t i = 0; i < f.image.numel(); ++i) mean += f.image[i];
    mean /= f.image.numel();
    EXPECT_GT(mean, 0.1);
    EXPECT_LT(mean, 0.9);
    const int64_t n = f.num_points();
    EXPECT_GT(n, 10000) << "frame " << k;
    EXPECT_FALSE(f.labels.defined());
    // Independent projection P2 * R0_rect * Tr_velo_to_cam from the file's numbers.
    kitti::CalibFile cf = kitti::CalibFile::read(object_root() + "/calib/" + kitti::frame_file(k, "txt"));
    auto p2 = cf.get("P2", 12), r0 = cf.get("R0_rect", 9), tr = cf.get("Tr_velo_to_cam", 12);
    double RT[12];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) {
        double s = 0;
        for (int j = 0; j < 3; ++j) s += r0[3 * r + j] * tr[4 * j + c];
        RT[4 * r + c] = s;
      }
    Mat34 P{};
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) {
        double s = 0;
        for (int j = 0; j < 3; ++j) s += p2[4 * r + j] * RT[4 * j + c];
        if (c == 3) s += p2[4 * r + 3];
        P[4 * r + c] = s;
      }
    Tensor scan = kitti::read_velodyne(object_root() + "/velodyne/" + kitti::frame_file(k, "bin"));
    Expected e = project_naive(scan, P, sizes[k][0], sizes[k][1]);
    ASSERT_EQ(static_cast<int64_t>(e.index.size()), n);
    int64_t mismatch = 0;
    for (int64_t i = 0; i < n; ++i) mismatch += f.pixels[2 * i] != e.row[i] || f.pixels[2 * i + 1] != e.col[i];
    // Summation order may move a point sitting exactly on a pixel border; none do here.
    EXPECT_EQ(mismatch, 0);
  }
}
