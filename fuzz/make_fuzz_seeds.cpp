// Writes the fuzz targets' seed corpora with comac's own writers: a few valid inputs (a tiny
// scan and its labels, calibration files, tiny PNGs, a small checkpoint, the built-in presets,
// stream configs) and some broken ones. Run by hand; the files are kept in fuzz/corpus/.
//   make_fuzz_seeds fuzz/corpus
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "autograd/checkpoint.h"
#include "comac/data/io/png.h"
#include "comac/data/kitti/calib.h"
#include "comac/data/kitti/scan_files.h"
#include "comac/data/stream_config.h"
#include "comac/models/preset.h"
#include "tensor/file_io.h"

using namespace comac;
using namespace comac::data;
namespace fs = std::filesystem;

namespace {
std::string root;

void put(const std::string& target, const std::string& name, const std::string& bytes) {
  fs::create_directories(root + "/" + target);
  std::ofstream(root + "/" + target + "/" + name, std::ios::binary) << bytes;
}
std::string slurp(const std::string& path) {
  std::vector<unsigned char> b = read_file_bytes(path, "seed");
  return std::string(b.begin(), b.end());
}
std::string tmp(const std::string& name) { return (fs::temp_directory_path() / ("comac-seed-" + name)).string(); }

// fuzz_semantic_kitti input: u16 length of the .bin part, the .bin, the .label.
std::string scan_pair(const std::vector<float>& pts, const std::vector<uint32_t>& labels, int64_t cut = -1) {
  Tensor t = Tensor::empty({static_cast<int64_t>(pts.size() / 4), 4});
  if (!pts.empty()) std::memcpy(t.data(), pts.data(), pts.size() * 4);
  kitti::write_velodyne(tmp("s.bin"), t);
  kitti::write_labels(tmp("s.label"), labels);
  std::string bin = slurp(tmp("s.bin"));
  if (cut >= 0) bin.resize(static_cast<size_t>(cut));
  std::string out(2, '\0');
  out[0] = static_cast<char>(bin.size() & 0xFF);
  out[1] = static_cast<char>(bin.size() >> 8);
  return out + bin + slurp(tmp("s.label"));
}

void kitti_seeds() {
  // Points in front of the car (x forward), in and out of view, behind, and their labels.
  std::vector<float> pts = {10, 0, -1, 0.3f, 20, 5, 0, 0.5f, 8, -3, -1.5f, 0.1f, -5, 0, 0, 0.9f, 30, 40, 2, 0.2f};
  std::vector<uint32_t> labels = {40, 10 | (7u << 16), 50, 70, 0};
  put("semantic_kitti", "valid_5_points", scan_pair(pts, labels));
  put("semantic_kitti", "labels_mismatch_3_for_5", scan_pair(pts, {40, 40, 10}));
  put("semantic_kitti", "truncated_bin_17_bytes", scan_pair(pts, labels, 17));
  std::vector<float> nan = pts;
  nan[5] = NAN;
  put("semantic_kitti", "nan_coordinate", scan_pair(nan, labels));
  put("semantic_kitti", "empty_scan", scan_pair({}, {}));
}

void calib_seeds() {
  Calib c;
  c.P2 = {718.856, 0, 607.1928, 45.38225, 0, 718.856, 185.2157, -0.1130887, 0, 0, 1, 0.003779761};
  c.velo_to_cam = mat44_from_34({4.276802e-04, -9.999672e-01, -8.084491e-03, -1.198459e-02, -7.210626e-03,
                                        8.081198e-03, -9.999413e-01, -5.403984e-02, 9.999738e-01, 4.859485e-04,
                                        -7.206933e-03, -2.921968e-01});
  kitti::write_odometry_calib(tmp("calib.txt"), c);
  put("calib", "odometry_calib_txt", slurp(tmp("calib.txt")));
  put("calib", "object_calib_txt",
      "P0: 700 0 300 0 0 700 100 0 0 0 1 0\nP2: 700 0 300 40 0 700 100 0.1 0 0 1 0.003\n"
      "R0_rect: 0.9999 0.0098 -0.0074 -0.0098 0.9999 -0.0043 0.0074 0.0043 1\n"
      "Tr_velo_to_cam: 0 -1 0 0.01 0 0 -1 -0.05 1 0 0 -0.3\n");
  put("calib", "short_key", "P2: 1 2 3\nTr: 1 2 3 4 5 6 7 8 9 10 11 12\n");
  put("calib", "garbage_number", "P2: 1 2 3 4 5 6 7 8 9 10 11 12\nTr: 1 2 x 4\n");
  put("calib", "duplicate_key_and_nan", "P2: nan 1e999\r\nP2: 1\n:\n");
}

void png_seeds() {
  Rgb8Image img;
  img.width = 5;
  img.height = 3;
  for (int i = 0; i < 15; ++i)
    for (int c = 0; c < 3; ++c) img.rgb.push_back(static_cast<uint8_t>(i * 17 + c * 80));
  write_png_rgb8(tmp("a.png"), img);
  const std::string rgb = slurp(tmp("a.png"));
  put("png", "rgb_5x3", rgb);
  Gray16Image g;
  g.width = 4;
  g.height = 2;
  g.values = {0, 10, 40, 65535, 252, 1, 99, 70};
  write_png_gray16(tmp("g.png"), g);
  put("png", "gray16_4x2", slurp(tmp("g.png")));
  put("png", "rgb_cut_in_half", rgb.substr(0, rgb.size() / 2));
  put("png", "not_a_png", "this is not a png file at all, just text");
}

void checkpoint_seeds() {
  ag::Checkpoint ck;
  Tensor w = Tensor::empty({2, 3});
  for (int i = 0; i < 6; ++i) w[i] = 0.5f * i - 1.0f;
  ck.put("net.weight", w);
  Tensor s = Tensor::empty({});
  s[0] = 3.0f;
  ck.put("scalar", s);
  LongTensor l = LongTensor::empty({4});
  for (int i = 0; i < 4; ++i) l[i] = 1000 * i - 7;
  ck.put_long("state.frames", l);
  ck.put_long("empty", LongTensor::empty({0, 3}));
  ck.set_meta("preset", "{\"name\": \"x\"}");
  ck.set_meta("format", "test");
  ck.save(tmp("c.ckpt"));
  const std::string b = slurp(tmp("c.ckpt"));
  put("checkpoint", "small_checkpoint", b);
  put("checkpoint", "truncated", b.substr(0, b.size() - 20));
  std::string flipped = b;
  flipped[40] ^= 0x5A;
  put("checkpoint", "bad_checksum", flipped);
  put("checkpoint", "empty_checkpoint", [] {
    ag::Checkpoint e;
    e.save(tmp("e.ckpt"));
    return slurp(tmp("e.ckpt"));
  }());
}

void preset_seeds() {
  for (const std::string& name : models::builtin_preset_names())
    put("json_preset", "preset_" + name, models::preset_to_json(models::load_preset(name)).dump() + "\n");
  put("json_preset", "minimal_preset",
      "{\"name\": \"tiny\", \"net2d\": {}, \"net3d\": {\"m\": 4, \"levels\": 3}, \"pretrain\": {\"batch\": 1}}");
  put("json_preset", "unknown_key", "{\"name\": \"t\", \"net2d\": {\"widthz\": [1]}, \"net3d\": {}, \"pretrain\": {}}");
  put("json_preset", "wrong_type", "{\"name\": 3, \"net2d\": [], \"net3d\": {}, \"pretrain\": {}}");
  put("json_preset", "json_escapes_and_numbers",
      "// a comment\n[\"\\u00e9\\ud83d\\ude00\\n\", -0.5e-3, 1E+2, true, false, null, {\"a\": {}}]");
  put("json_preset", "broken_json", "{\"name\": \"x\", \"net2d\": {\"widths\": [1, 2,");
}

void stream_seeds() {
  for (const std::string& name : builtin_stream_names()) put("stream_config", "builtin_" + name, builtin_stream_text(name));
  put("stream_config", "all_keys",
      "# every key\nstream t\nclasses s2w\nimage 64x48\ndefault frames=3 style=kitti\n"
      "sequence a seed=7 part=1/2 conditions=night+rain lidar=hdl64 camera=kitti step=0.5 lidar_beams=16 "
      "lidar_top=2 lidar_bottom=-24.8 lidar_step=0.4 lidar_height=1.7 lidar_range=80\n"
      "sequence b path=/data/sequences/00 frames=2\n");
  put("stream_config", "bad_key", "stream t\nsequence a speed=3\n");
  put("stream_config", "bad_part", "sequence a part=3/2\nsequence a\n");
  put("stream_config", "no_sequence", "stream t\nimage 10x10\n");
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_fuzz_seeds <corpus dir>\n");
    return 2;
  }
  root = argv[1];
  kitti_seeds();
  calib_seeds();
  png_seeds();
  checkpoint_seeds();
  preset_seeds();
  stream_seeds();
  return 0;
}
