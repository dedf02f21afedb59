// Benchmark frames for the sparse engine, from ../shared/data (COMAC_SHARED_DATA, else the
// path next to the source tree):
//   0: the bench-scan frame the peer libraries were measured on, its 20,079 voxels; the
//      network benchmarks get one point at the centre of each (so they run on exactly that
//      frame: its 26,902 points are rounded to 0.1 mm and do not re-voxelize to it exactly);
//   1: the in-view points of SemanticKITTI sequence 00 frame 000000 (projected with P2 * Tr, kept when x > 0 and 0 < u < 1241, 0 < v < 376, as
// xMUDA's preprocessing);
//   2: the 26,902 bench-scan points themselves (xMUDA's voxelization: 19,604 voxels).
// When the data is absent a generated frame of the same kind (ground,
// walls, boxes) stands in, and the benchmark says so on stderr and in its label.
#pragma once
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "sparse_conv/coords.h"
#include "sparse_conv/radix_sort.h"
#include "tensor/random.h"
#include "tensor/tensor.h"

namespace comac::bench {

inline std::string shared_data() {
  if (const char* e = std::getenv("COMAC_SHARED_DATA")) return e;
#ifdef COMAC_SHARED_DATA_DEFAULT
  return COMAC_SHARED_DATA_DEFAULT;
#else
  return "../shared/data";
#endif
}

struct BenchFrame {
  std::string name;
  Tensor points;          // [N, 3] metres
  sparse::KeyTensor keys;  // level-0 voxels at 5 cm, sorted (for the engine-level benchmarks)
  bool generated = false;
  bool shift_to_min = true;  // voxelize option for the network benchmarks
};

inline sparse::KeyTensor sorted_keys(std::vector<uint64_t> k) {
  std::vector<uint64_t> scratch(k.size());
  sparse::radix_sort(k.data(), scratch.data(), static_cast<int64_t>(k.size()));
  size_t u = 0;
  for (size_t i = 0; i < k.size(); ++i)
    if (u == 0 || k[i] != k[u - 1]) k[u++] = k[i];
  sparse::KeyTensor t = sparse::KeyTensor::empty({static_cast<int64_t>(u)});
  for (size_t i = 0; i < u; ++i) t[static_cast<int64_t>(i)] = k[i];
  return t;
}

// Voxels at 5 cm of a cloud, shifted to >= 0 (what voxelize does, without the extent check).
inline sparse::KeyTensor voxel_keys(const Tensor& pts) {
  double lo[3] = {INFINITY, INFINITY, INFINITY};
  const int64_t n = pts.size(0);
  for (int64_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], pts[i * 3 + a] * 20.0);
  std::vector<uint64_t> k;
  for (int64_t i = 0; i < n; ++i) {
    int64_t c[3];
    for (int a = 0; a < 3; ++a) c[a] = static_cast<int64_t>(std::floor(pts[i * 3 + a] * 20.0 - lo[a]));
    k.push_back(sparse::pack_key(0, c[0], c[1], c[2]));
  }
  return sorted_keys(std::move(k));
}

inline Tensor to_tensor(const std::vector<float>& xyz) {
  Tensor t = Tensor::empty({static_cast<int64_t>(xyz.size() / 3), 3});
  for (size_t i = 0; i < xyz.size(); ++i) t[static_cast<int64_t>(i)] = xyz[i];
  return t;
}

// A LiDAR-like stand-in: 64 beams over +5..-25 degrees, 90 degrees of azimuth, a ground plane
// 1.7 m below the sensor, walls at 25 m and a few boxes.
inline std::vector<float> generated_cloud() {
  std::vector<float> p;
  for (int beam = 0; beam < 64; ++beam) {
    const double el = (5.0 - 30.0 * beam / 63.0) * M_PI / 180.0;
    for (int s = 0; s < 420; ++s) {
      const double az = (-45.0 + 90.0 * s / 419.0) * M_PI / 180.0;
      const double dx = std::cos(el) * std::cos(az), dy = std::cos(el) * std::sin(az), dz = std::sin(el);
      double t = 70.0;
      if (dz < 0) t = std::min(t, -1.7 / dz);  // ground
      t = std::min(t, 25.0 / dx);               // wall
      for (int b = 0; b < 6; ++b) {             // boxes: 4 x 2 x 1.6 m at 8 + 3b m
        const double x0 = 8.0 + 3.0 * b, y0 = -6.0 + 2.2 * b;
        const double tb = x0 / dx;
        const double y = tb * dy, z = tb * dz;
        if (y > y0 && y < y0 + 2.0 && z > -1.7 && z < -0.1) t = std::min(t, tb);
      }
      if (t >= 70.0) continue;
      p.push_back(static_cast<float>(t * dx));
      p.push_back(static_cast<float>(t * dy));
      p.push_back(static_cast<float>(t * dz));
    }
  }
  return p;
}

inline bool read_xyz(const std::string& path, std::vector<float>& xyz) {
  std::ifstream f(path);
  if (!f) return false;
  float a, b, c;
  while (f >> a >> b >> c) xyz.insert(xyz.end(), {a, b, c});
  return !xyz.empty();
}

inline BenchFrame generated_frame(const std::string& wanted) {
  std::fprintf(stderr, "bench: %s not found under %s; using a generated frame instead\n", wanted.c_str(),
               shared_data().c_str());
  BenchFrame f;
  f.name = "generated (" + wanted + " absent)";
  f.points = to_tensor(generated_cloud());
  f.keys = voxel_keys(f.points);
  f.generated = true;
  return f;
}

inline BenchFrame bench_scan_frame() {
  std::vector<float> vox;
  if (!read_xyz(shared_data() + "/bench-scan/voxels.txt", vox)) return generated_frame("bench-scan");
  BenchFrame f;
  f.name = "bench-scan";
  std::vector<uint64_t> k;
  std::vector<float> centres;
  for (size_t i = 0; i < vox.size(); i += 3) {
    k.push_back(sparse::pack_key(0, static_cast<int64_t>(vox[i]), static_cast<int64_t>(vox[i + 1]),
                                 static_cast<int64_t>(vox[i + 2])));
    for (int a = 0; a < 3; ++a) centres.push_back((vox[i + a] + 0.5f) / 20.0f);
  }
  f.keys = sorted_keys(std::move(k));
  f.points = to_tensor(centres);
  f.shift_to_min = false;  // the voxels are >= 0 already; a shift by the minimum centre would halve them
  return f;
}

inline BenchFrame bench_scan_points_frame() {
  std::vector<float> pts;
  if (!read_xyz(shared_data() + "/bench-scan/points.txt", pts)) return generated_frame("bench-scan points");
  BenchFrame f;
  f.name = "bench-scan-points";
  f.points = to_tensor(pts);
  f.keys = voxel_keys(f.points);
  return f;
}

// xMUDA's SemanticKITTI preprocessing of one scan: in-view points only.
inline BenchFrame kitti_frame() {
  const std::string dir = shared_data() + "/semantickitti-seq00/sequences/00/";
  std::ifstream calib(dir + "calib.txt");
  std::ifstream scan(dir + "velodyne/000000.bin", std::ios::binary);
  if (!calib || !scan) return generated_frame("semantickitti-seq00 frame 000000");
  double P2[12] = {}, Tr[12] = {};
  std::string line;
  while (std::getline(calib, line)) {
    std::istringstream s(line);
    std::string tag;
    s >> tag;
    double* dst = tag == "P2:" ? P2 : tag == "Tr:" ? Tr : nullptr;
    if (dst)
      for (int i = 0; i < 12; ++i) s >> dst[i];
  }
  std::vector<float> raw;
  float v[4];
  while (scan.read(reinterpret_cast<char*>(v), sizeof(v))) raw.insert(raw.end(), v, v + 4);
  // proj = P2 [3x4] * [Tr; 0 0 0 1] [4x4].
  double proj[12];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) {
      double s = P2[r * 4 + 3] * (c == 3 ? 1.0 : 0.0);
      for (int k = 0; k < 3; ++k) s += P2[r * 4 + k] * Tr[k * 4 + c];
      proj[r * 4 + c] = s;
    }
  std::vector<float> kept;
  for (size_t i = 0; i + 3 < raw.size(); i += 4) {
    const double x = raw[i], y = raw[i + 1], z = raw[i + 2];
    if (!(x > 0)) continue;
    const double q[3] = {proj[0] * x + proj[1] * y + proj[2] * z + proj[3], proj[4] * x + proj[5] * y + proj[6] * z + proj[7],
                         proj[8] * x + proj[9] * y + proj[10] * z + proj[11]};
    const double u = q[0] / q[2], w = q[1] / q[2];
    if (u > 0 && u < 1241 && w > 0 && w < 376) kept.insert(kept.end(), {raw[i], raw[i + 1], raw[i + 2]});
  }
  BenchFrame f;
  f.name = "kitti-00-000000";
  f.points = to_tensor(kept);
  f.keys = voxel_keys(f.points);
  return f;
}

// Loaded once each, on first use.
inline const BenchFrame& bench_frame(int64_t which) {
  if (which == 0) {
    static BenchFrame f = bench_scan_frame();
    return f;
  }
  if (which == 1) {
    static BenchFrame f = kitti_frame();
    return f;
  }
  static BenchFrame f = bench_scan_points_frame();
  return f;
}

}  // namespace comac::bench
