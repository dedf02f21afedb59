// The SemanticKITTI writer and reader round trip, the crop, PNG / PLY files, and every kind of
// bad input: each a comac::Error that names the file (and the line or key).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>

#include "comac/data/crop.h"
#include "comac/data/io/ply.h"
#include "comac/data/io/png.h"
#include "comac/data/kitti/calib.h"
#include "comac/data/kitti/kitti_object.h"
#include "comac/data/geometry/projection.h"
#include "comac/data/kitti/scan_files.h"
#include "comac/data/kitti/semantic_kitti.h"
#include "comac/data/stream.h"
#include "tests/comac/needs_simulator.h"
#include "tests/support/error_text.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::data;
namespace fs = std::filesystem;

namespace {

void write_bytes(const std::string& path, const void* data, size_t n) {
  std::ofstream f(path, std::ios::binary);
  f.write(static_cast<const char*>(data), static_cast<std::streamsize>(n));
}
void write_text(const std::string& path, const std::string& s) { write_bytes(path, s.data(), s.size()); }
template <class T>
bool same_bytes(const BasicTensor<T>& a, const BasicTensor<T>& b) {
  return a.defined() && b.defined() && a.shape() == b.shape() &&
         std::memcmp(a.data(), b.data(), sizeof(T) * a.numel()) == 0;
}
const char* kCalib =
    "P0: 700 0 300 0 0 700 100 0 0 0 1 0\n"
    "P2: 700 0 300 40 0 700 100 0.1 0 0 1 0.003\n"
    "Tr: 0 -1 0 0.01 0 0 -1 -0.05 1 0 0 -0.3\n";

}  // namespace

TEST(SemanticKittiLayout, SimulatedStreamRoundTrips) {
  COMAC_SKIP_WITHOUT_SIMULATOR();
  const std::string root = test::temp_dir("sk-roundtrip");
  StreamOptions o;
  o.frames = 2;
  o.width = 96;
  o.height = 64;
  StreamConfig cfg = builtin_stream("s2s");
  cfg.sequences = {cfg.sequences[0], cfg.sequences[9]};  // 01-Spring, 02-S-Rain
  Stream stream(cfg, o);
  kitti::SemanticKittiWriter writer(root);
  std::vector<Frame> written;
  Frame f;
  while (stream.next(f)) {
    writer.write(f, stream.current_calib(), stream.classes());
    written.push_back(f);
    f = Frame();  // the next frame must not reuse these tensors
  }
  ASSERT_EQ(written.size(), 4u);
  for (const Frame& w : written) {
    kitti::SemanticKittiSequence seq(root + "/sequences/" + w.sequence, s2s_classes());
    ASSERT_EQ(seq.num_frames(), 2);
    Frame r;
    seq.load(w.index, r);
    EXPECT_EQ(r.sequence, w.sequence);
    EXPECT_TRUE(same_bytes(r.points, w.points)) << w.sequence << "/" << w.index;
    EXPECT_TRUE(same_bytes(r.pixels, w.pixels)) << "the reader's projection gives the simulator's pixels";
    EXPECT_TRUE(same_bytes(r.labels, w.labels));
    EXPECT_TRUE(same_bytes(r.raw_labels, w.raw_labels));
    EXPECT_TRUE(same_bytes(r.image, w.image));
    EXPECT_TRUE(same_bytes(r.label_image, w.label_image));
    // The other benchmark's classes from the same files.
    kitti::SemanticKittiSequence other(root + "/sequences/" + w.sequence, s2w_classes());
    Frame r2;
    other.load(w.index, r2);
    for (int64_t i = 0; i < r2.num_points(); ++i) ASSERT_EQ(r2.labels[i], s2w_classes().map_raw(w.raw_labels[i]));
  }
  // The same folder as a stream from disk.
  StreamConfig disk = parse_stream_config("sequence a path=" + root + "/sequences/01-Spring frames=10\n", "disk");
  Stream ds(disk);
  EXPECT_EQ(ds.total_frames(), 2) << "a folder's sequence counts the frames on disk, not its cap of 10";
  Frame d;
  int n = 0;
  while (ds.next(d)) {
    EXPECT_EQ(ds.current_sequence().frames, 2);
    ++n;
  }
  EXPECT_EQ(n, 2);
  fs::remove_all(root);
}

TEST(SemanticKittiLayout, CalibWritesExactly) {
  const std::string dir = test::temp_dir("calib");
  Calib c;
  c.P2 = {721.5377, 0, 609.5593, 44.85728, 0, 721.5377, 172.854, 0.2163791, 0, 0, 1, 0.002745884};
  c.velo_to_cam = mat44_from_34({7.533745e-03, -9.999714e-01, -6.166020e-04, -4.069766e-03, 1.480249e-02,
                                        7.280733e-04, -9.998902e-01, -7.631618e-02, 9.998621e-01, 7.523790e-03,
                                        1.480755e-02, -2.717806e-01});
  kitti::write_odometry_calib(dir + "/calib.txt", c);
  Calib r = kitti::read_odometry_calib(dir + "/calib.txt");
  EXPECT_EQ(r.P2, c.P2);
  EXPECT_EQ(r.velo_to_cam, c.velo_to_cam);
  fs::remove_all(dir);
}

TEST(Crop, BottomCropAsXmuda) {
  // left = int(u * (W + 1 - 480)), top = H - 302.
  CropWindow w = bottom_crop_window(376, 1241, 0.5f);
  EXPECT_EQ(w.left, 381);
  EXPECT_EQ(w.top, 74);
  EXPECT_EQ(bottom_crop_window(376, 1241, 0.0f).left, 0);
  EXPECT_EQ(bottom_crop_window(376, 1241, 0.9999f).left, 761);  // W - 480 at most
  EXPECT_THROW(bottom_crop_window(300, 1241, 0.5f), Error);
  // A synthetic frame: image value = row * 1000 + col (in channel 0), points at known pixels.
  Frame f;
  f.height = 376, f.width = 1241;
  f.image = Tensor::zeros({3, 376, 1241});
  for (int64_t r = 0; r < 376; ++r)
    for (int64_t c = 0; c < 1241; ++c) f.image[r * 1241 + c] = static_cast<float>(r * 1000 + c);
  const int32_t px[5][2] = {{10, 10}, {74, 381}, {375, 860}, {200, 861}, {73, 500}};
  f.points = Tensor::zeros({5, 4});
  f.pixels = IntTensor::empty({5, 2});
  f.labels = IntTensor::empty({5});
  for (int i = 0; i < 5; ++i) {
    f.pixels[2 * i] = px[i][0], f.pixels[2 * i + 1] = px[i][1];
    f.points[4 * i] = static_cast<float>(i);
    f.labels[i] = i;
  }
  Frame c = crop_frame(f, w);
  EXPECT_EQ(c.image.shape(), Shape({3, 302, 480}));
  EXPECT_EQ(c.image[0], 74 * 1000 + 381);
  EXPECT_EQ(c.image[301 * 480 + 479], 375 * 1000 + 860);
  ASSERT_EQ(c.num_points(), 2);  // (74, 381) and (375, 860); col 861 and row 73 are outside
  EXPECT_EQ(c.points[0], 1.0f);
  EXPECT_EQ(c.pixels[0], 0);
  EXPECT_EQ(c.pixels[1], 0);
  EXPECT_EQ(c.points[4], 2.0f);
  EXPECT_EQ(c.pixels[2], 301);
  EXPECT_EQ(c.pixels[3], 479);
  EXPECT_EQ(c.labels[1], 2);
}

TEST(Files, PngAndLabelPngRoundTrip) {
  const std::string dir = test::temp_dir("png");
  Tensor img = Tensor::empty({3, 5, 7});
  for (int64_t i = 0; i < img.numel(); ++i) img[i] = static_cast<float>((i * 37) % 256) / 255.0f;
  write_png_image(dir + "/a.png", img);
  Tensor back = read_png_image(dir + "/a.png");
  EXPECT_TRUE(same_bytes(img, back));
  Gray16Image g;
  g.width = 4, g.height = 3;
  g.values = {0, 1, 40, 255, 256, 1000, 65535, 48, 50, 70, 71, 99};
  write_png_gray16(dir + "/l.png", g);
  Gray16Image gb = read_png_gray16(dir + "/l.png");
  EXPECT_EQ(gb.values, g.values);
  EXPECT_NE(test::error_text([&] { read_png_gray16(dir + "/a.png"); }).find("16-bit"), std::string::npos);
  Tensor bad = img.clone();
  bad[3] = 1.5f;
  EXPECT_NE(test::error_text([&] { write_png_image(dir + "/b.png", bad); }).find("outside [0, 1]"), std::string::npos);
  fs::remove_all(dir);
}

TEST(Files, PlyHasItsHeaderAndRecords) {
  const std::string dir = test::temp_dir("ply");
  Tensor pts = Tensor::empty({3, 4});
  for (int64_t i = 0; i < 12; ++i) pts[i] = static_cast<float>(i) * 0.5f;
  IntTensor lab = IntTensor::empty({3});
  lab[0] = 0, lab[1] = -100, lab[2] = 10;
  write_ply(dir + "/c.ply", pts, {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}}, lab);
  std::vector<unsigned char> bytes = kitti::read_file_bytes(dir + "/c.ply", "ply");
  std::string text(bytes.begin(), bytes.end());
  size_t end = text.find("end_header\n");
  ASSERT_NE(end, std::string::npos);
  EXPECT_NE(text.find("element vertex 3"), std::string::npos);
  const unsigned char* rec = bytes.data() + end + 11;
  ASSERT_EQ(bytes.size() - (end + 11), 3u * 23);
  float x;
  int32_t l;
  std::memcpy(&x, rec + 23 + 4, 4);
  EXPECT_EQ(x, 2.5f);  // point 1, y
  std::memcpy(&l, rec + 23 + 19, 4);
  EXPECT_EQ(l, -100);
  EXPECT_EQ(rec[2 * 23 + 18], 9);
  fs::remove_all(dir);
}

TEST(BadInput, TruncatedVelodyneScan) {
  const std::string dir = test::temp_dir("bad-bin");
  float v[5] = {1, 2, 3, 0.5f, 7};
  write_bytes(dir + "/000000.bin", v, 17);
  std::string e = test::error_text([&] { kitti::read_velodyne(dir + "/000000.bin"); });
  EXPECT_NE(e.find(dir + "/000000.bin"), std::string::npos) << e;
  EXPECT_NE(e.find("multiple of 16"), std::string::npos) << e;
  e = test::error_text([&] { kitti::read_velodyne(dir + "/missing.bin"); });
  EXPECT_NE(e.find("missing.bin"), std::string::npos) << e;
  fs::remove_all(dir);
}

TEST(BadInput, NanCoordinates) {
  const std::string dir = test::temp_dir("bad-nan");
  float v[8] = {1, 2, 3, 0.5f, 4, NAN, 1, 0.2f};
  write_bytes(dir + "/000000.bin", v, sizeof(v));
  std::string e = test::error_text([&] { kitti::read_velodyne(dir + "/000000.bin"); });
  EXPECT_NE(e.find("000000.bin"), std::string::npos) << e;
  EXPECT_NE(e.find("point 1"), std::string::npos) << e;
  std::vector<ProjectedPoint> out;
  Mat34 P = {700, 0, 300, 0, 0, 700, 100, 0, 0, 0, 1, 0};
  e = test::error_text([&] { project_points(out, v, 2, 4, P, 200, 600, "cloud.bin"); });
  EXPECT_NE(e.find("cloud.bin: point 1"), std::string::npos) << e;
  fs::remove_all(dir);
}

TEST(BadInput, LabelCountMismatch) {
  const std::string dir = test::temp_dir("bad-label");
  uint32_t l[3] = {40, 40, 10};
  write_bytes(dir + "/000000.label", l, sizeof(l));
  std::string e = test::error_text([&] { kitti::read_labels(dir + "/000000.label", 4); });
  EXPECT_NE(e.find("000000.label"), std::string::npos) << e;
  EXPECT_NE(e.find("3 labels"), std::string::npos) << e;
  EXPECT_NE(e.find("4 points"), std::string::npos) << e;
  // Through the sequence reader as well.
  fs::create_directories(dir + "/seq/velodyne");
  fs::create_directories(dir + "/seq/labels");
  write_text(dir + "/seq/calib.txt", kCalib);
  float pts[8] = {5, 0, 0, 0.1f, 6, 1, 0, 0.2f};
  write_bytes(dir + "/seq/velodyne/000000.bin", pts, sizeof(pts));
  write_bytes(dir + "/seq/labels/000000.label", l, sizeof(l));
  kitti::SemanticKittiSequence seq(dir + "/seq", s2s_classes());
  Frame f;
  e = test::error_text([&] { seq.load(0, f); });
  EXPECT_NE(e.find("labels/000000.label"), std::string::npos) << e;
  fs::remove_all(dir);
}

TEST(BadInput, CalibrationKeysAndLines) {
  const std::string dir = test::temp_dir("bad-calib");
  write_text(dir + "/no_tr.txt", "P0: 1 2 3 4 5 6 7 8 9 10 11 12\nP2: 1 2 3 4 5 6 7 8 9 10 11 12\n");
  std::string e = test::error_text([&] { kitti::read_odometry_calib(dir + "/no_tr.txt"); });
  EXPECT_NE(e.find("no_tr.txt"), std::string::npos) << e;
  EXPECT_NE(e.find("missing key Tr"), std::string::npos) << e;
  write_text(dir + "/short.txt", "P2: 1 2 3\nTr: 1 2 3 4 5 6 7 8 9 10 11 12\n");
  e = test::error_text([&] { kitti::read_odometry_calib(dir + "/short.txt"); });
  EXPECT_NE(e.find("key P2 has 3 numbers"), std::string::npos) << e;
  write_text(dir + "/garbage.txt", "P2: 1 2 3 4 5 6 7 8 9 10 11 12\nTr: 1 2 x 4\n");
  e = test::error_text([&] { kitti::read_odometry_calib(dir + "/garbage.txt"); });
  EXPECT_NE(e.find("garbage.txt:2"), std::string::npos) << e;
  write_text(dir + "/obj.txt", "P2: 1 2 3 4 5 6 7 8 9 10 11 12\nTr_velo_to_cam: 1 2 3 4 5 6 7 8 9 10 11 12\n");
  e = test::error_text([&] { kitti::read_object_calib(dir + "/obj.txt"); });
  EXPECT_NE(e.find("missing key R0_rect"), std::string::npos) << e;
  e = test::error_text([&] { kitti::read_odometry_calib(dir + "/none.txt"); });
  EXPECT_NE(e.find("none.txt"), std::string::npos) << e;
  fs::remove_all(dir);
}

TEST(BadInput, UnreadableAndCorruptPng) {
  const std::string dir = test::temp_dir("bad-png");
  std::string e = test::error_text([&] { read_png_image(dir + "/absent.png"); });
  EXPECT_NE(e.find("absent.png"), std::string::npos) << e;
  write_text(dir + "/text.png", "this is not a png file at all, just text");
  e = test::error_text([&] { read_png_image(dir + "/text.png"); });
  EXPECT_NE(e.find("text.png"), std::string::npos) << e;
  // A real PNG cut in the middle of its image data.
  Tensor img = Tensor::empty({3, 64, 64});
  for (int64_t i = 0; i < img.numel(); ++i) img[i] = static_cast<float>((i * 7919) % 256) / 255.0f;
  write_png_image(dir + "/full.png", img);
  std::vector<unsigned char> bytes = kitti::read_file_bytes(dir + "/full.png", "png");
  write_bytes(dir + "/cut.png", bytes.data(), bytes.size() / 2);
  e = test::error_text([&] { read_png_image(dir + "/cut.png"); });
  EXPECT_NE(e.find("cut.png"), std::string::npos) << e;
  // Through the object-layout reader: the error names the image.
  fs::create_directories(dir + "/obj/calib");
  fs::create_directories(dir + "/obj/velodyne");
  fs::create_directories(dir + "/obj/image_2");
  write_text(dir + "/obj/calib/000000.txt",
             "P2: 700 0 300 0 0 700 100 0 0 0 1 0\nR0_rect: 1 0 0 0 1 0 0 0 1\n"
             "Tr_velo_to_cam: 0 -1 0 0 0 0 -1 0 1 0 0 0\n");
  float pts[4] = {5, 0, 0, 0.1f};
  write_bytes(dir + "/obj/velodyne/000000.bin", pts, sizeof(pts));
  write_bytes(dir + "/obj/image_2/000000.png", bytes.data(), bytes.size() / 3);
  Frame f;
  e = test::error_text([&] { kitti::load_kitti_object_frame(dir + "/obj", 0, f); });
  EXPECT_NE(e.find("image_2/000000.png"), std::string::npos) << e;
  fs::remove_all(dir);
}
