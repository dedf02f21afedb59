// Regressions for the data readers' bad-input findings (fuzz/ and the review that wrote the
// fuzz targets): each input once crashed, allocated without bound or was silently cut, and
// must now be a comac::Error naming what and where.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "comac/data/io/png.h"
#include "comac/data/kitti/calib.h"
#include "comac/data/kitti/scan_files.h"
#include "comac/data/stream_config.h"
#include "tensor/error.h"
#include "tests/support/error_text.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::data;
namespace fs = std::filesystem;

namespace {

void put_be32(std::string& s, uint32_t v) {
  for (int k = 3; k >= 0; --k) s += static_cast<char>((v >> (8 * k)) & 0xFF);
}
// One PNG chunk with its CRC (as libpng checks it).
void chunk(std::string& png, const char* type, const std::string& body) {
  put_be32(png, static_cast<uint32_t>(body.size()));
  std::string tb = std::string(type, 4) + body;
  png += tb;
  put_be32(png, static_cast<uint32_t>(crc32(0, reinterpret_cast<const Bytef*>(tb.data()), static_cast<uInt>(tb.size()))));
}
// A PNG of 8-bit RGB whose header claims width x height, with a few bytes of image data.
std::string png_claiming(uint32_t width, uint32_t height) {
  std::string png = "\x89PNG\r\n\x1a\n";
  std::string ihdr;
  put_be32(ihdr, width);
  put_be32(ihdr, height);
  ihdr += std::string("\x08\x02\x00\x00\x00", 5);  // 8 bit, RGB, deflate, no filter, no interlace
  chunk(png, "IHDR", ihdr);
  chunk(png, "IDAT", std::string("\x78\x9c\x03\x00\x00\x00\x00\x01", 8));  // an empty zlib stream
  chunk(png, "IEND", "");
  return png;
}
const unsigned char* bytes(const std::string& s) { return reinterpret_cast<const unsigned char*>(s.data()); }
}  // namespace

TEST(FuzzRegressions, AFolderIsNotAScan) {
  // fopen + ftell on a folder reports 2^63 - 1 bytes: the reader allocated that (std::bad_alloc).
  const std::string dir = test::temp_dir("fuzz-folder");
  std::string e = test::error_text([&] { kitti::read_velodyne(dir); });
  EXPECT_NE(e.find("not a regular file"), std::string::npos) << e;
  EXPECT_NE(e.find(dir), std::string::npos) << e;
  e = test::error_text([&] { read_png_image(dir); });
  EXPECT_NE(e.find("not a regular file"), std::string::npos) << e;
  fs::remove_all(dir);
}

TEST(FuzzRegressions, PngHeaderLargerThanItsBytesIsRejectedBeforeAllocating) {
  // 100000 x 100000 RGB would be a 30 GB output buffer for a 60-byte file.
  const std::string huge = png_claiming(100000, 100000);
  std::string e = test::error_text([&] { decode_png_rgb8(bytes(huge), huge.size(), "huge.png"); });
  EXPECT_NE(e.find("huge.png"), std::string::npos) << e;
  EXPECT_NE(e.find("100000 x 100000"), std::string::npos) << e;
  EXPECT_NE(e.find("limit"), std::string::npos) << e;
  // Within the pixel limit, but more rows than 60 bytes can inflate to (1032:1 at most).
  const std::string tall = png_claiming(4000, 4000);
  e = test::error_text([&] { decode_png_gray16(bytes(tall), tall.size(), "tall.png"); });
  EXPECT_NE(e.find("can hold"), std::string::npos) << e;
  e = test::error_text([&] { decode_png_rgb8(bytes(tall), tall.size(), "tall.png"); });
  EXPECT_NE(e.find("can hold"), std::string::npos) << e;
  // A small header with the same empty data is a corrupt-data error from libpng, not a size one.
  const std::string small = png_claiming(3, 2);
  e = test::error_text([&] { decode_png_rgb8(bytes(small), small.size(), "small.png"); });
  EXPECT_NE(e.find("small.png: corrupt image data"), std::string::npos) << e;
}

TEST(FuzzRegressions, HighlyCompressibleImagesStillRead) {
  // The size bound must not reject real images: all black and all white KITTI-sized frames
  // compress about 1000:1 and read back pixel for pixel.
  const std::string dir = test::temp_dir("fuzz-png-bound");
  for (uint8_t v : {uint8_t{0}, uint8_t{255}}) {
    Rgb8Image img;
    img.width = 1241;
    img.height = 376;
    img.rgb.assign(3 * 1241 * 376, v);
    write_png_rgb8(dir + "/flat.png", img);
    std::vector<unsigned char> b = read_file_bytes(dir + "/flat.png", "test");
    Rgb8Image back = decode_png_rgb8(b.data(), b.size(), "flat.png");
    ASSERT_EQ(back.width, 1241);
    ASSERT_EQ(back.height, 376);
    EXPECT_EQ(back.rgb, img.rgb);
  }
  fs::remove_all(dir);
}

TEST(FuzzRegressions, ScanAndLabelsFromMemoryNameTheirSource) {
  float pts[8] = {5, 0, 0, 0.1f, 6, 1, INFINITY, 0.2f};
  std::string e = test::error_text([&] { kitti::parse_velodyne(reinterpret_cast<unsigned char*>(pts), 32, "mem.bin"); });
  EXPECT_NE(e.find("velodyne scan mem.bin: point 1"), std::string::npos) << e;
  e = test::error_text([&] { kitti::parse_velodyne(reinterpret_cast<unsigned char*>(pts), 31, "mem.bin"); });
  EXPECT_NE(e.find("31 bytes"), std::string::npos) << e;
  uint32_t labels[3] = {40, 10 | (5u << 16), 72};
  std::vector<uint32_t> ids = kitti::parse_labels(reinterpret_cast<unsigned char*>(labels), 12, 3, "mem.label");
  EXPECT_EQ(ids, (std::vector<uint32_t>{40, 10, 72}));  // the instance id (high 16 bits) dropped
  e = test::error_text([&] { kitti::parse_labels(reinterpret_cast<unsigned char*>(labels), 12, 2, "mem.label"); });
  EXPECT_NE(e.find("mem.label: 3 labels for a scan of 2 points"), std::string::npos) << e;
}

TEST(FuzzRegressions, CalibNulByteInsideALineIsAnError) {
  // strtod stops at a NUL: "P2: 1 2 ... \0 junk" used to read the numbers before the NUL and
  // silently drop the rest of the line.
  std::string text = "P2: 1 2 3 4 5 6 7 8 9 10 11 12\nTr: 1 2 3 4 5 6";
  text += '\0';
  text += " 7 8 9 10 11 12\n";
  std::string e = test::error_text([&] { kitti::CalibFile::parse(text, "nul.txt"); });
  EXPECT_NE(e.find("nul.txt:2"), std::string::npos) << e;
  EXPECT_NE(e.find("not a finite number"), std::string::npos) << e;
  // The same file without the NUL reads, with every number.
  text[text.find('\0')] = ' ';
  Calib c = kitti::odometry_calib(kitti::CalibFile::parse(text, "ok.txt"));
  EXPECT_EQ(c.velo_to_cam[11], 12.0);
}

TEST(FuzzRegressions, StreamConfigIntegersDoNotWrap) {
  // 4294967297 = 2^32 + 1 was cast to int: part=2^32+1/2^32+1 became part 1 of 1, and
  // lidar_beams=2^32+2 became 2 beams.
  std::string e = test::error_text([&] { parse_stream_config("sequence a part=4294967297/4294967297\n", "wrap.txt"); });
  EXPECT_NE(e.find("wrap.txt:1"), std::string::npos) << e;
  EXPECT_NE(e.find("part=4294967297"), std::string::npos) << e;
  e = test::error_text([&] { parse_stream_config("sequence a lidar_beams=4294967298\n", "wrap.txt"); });
  EXPECT_NE(e.find("lidar_beams=4294967298 is outside 2..256"), std::string::npos) << e;
  StreamConfig ok = parse_stream_config("sequence a part=2/3 lidar_beams=256\n", "ok.txt");
  EXPECT_EQ(ok.sequences[0].part, 2);
  EXPECT_EQ(ok.sequences[0].parts, 3);
  EXPECT_EQ(ok.sequences[0].lidar_beams, 256);
}

TEST(FuzzRegressions, StreamConfigTextRoundTripsFloatsExactly) {
  // to_text wrote floats with 6 digits, so step=0.123456789 read back as another float.
  StreamConfig c = parse_stream_config(
      "sequence a step=0.123456789 lidar_top=2.00000024 lidar_bottom=-24.8 lidar_range=79.9999924\n", "f.txt");
  StreamConfig d = parse_stream_config(to_text(c), "written");
  EXPECT_EQ(d.sequences[0].step, std::strtof("0.123456789", nullptr));
  EXPECT_EQ(d.sequences[0].lidar_top, std::strtof("2.00000024", nullptr));
  EXPECT_EQ(d.sequences[0].lidar_bottom, -24.8f);
  EXPECT_EQ(d.sequences[0].lidar_range, std::strtof("79.9999924", nullptr));
}
