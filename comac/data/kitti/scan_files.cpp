#include "comac/data/kitti/scan_files.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

#include "tensor/error.h"

namespace comac::data::kitti {

namespace {
using File = std::unique_ptr<FILE, int (*)(FILE*)>;
File open(const std::string& path, const char* mode) { return File(std::fopen(path.c_str(), mode), &std::fclose); }
}  // namespace

Tensor read_velodyne(const std::string& path) {
  std::vector<unsigned char> bytes = read_file_bytes(path, "velodyne scan");
  return parse_velodyne(bytes.data(), bytes.size(), path);
}

Tensor parse_velodyne(const unsigned char* data, size_t size, const std::string& path) {
  COMAC_CHECK(size % 16 == 0, "velodyne scan ", path, ": ", size,
              " bytes is not a multiple of 16 (4 float32 per point): truncated or not a .bin scan");
  const int64_t n = static_cast<int64_t>(size / 16);
  Tensor t = Tensor::empty({n, 4});
  if (n) std::memcpy(t.data(), data, size);
  const float* p = t.data();
  for (int64_t i = 0; i < 4 * n; ++i)
    COMAC_CHECK(std::isfinite(p[i]), "velodyne scan ", path, ": point ", i / 4, " has a non-finite value (",
                p[i], ") in field ", i % 4);
  return t;
}

void write_velodyne(const std::string& path, const Tensor& points) {
  COMAC_CHECK(points.defined() && points.dim() == 2 && points.size(1) == 4, "velodyne scan ", path,
              ": points must be [N, 4]");
  File f = open(path, "wb");
  COMAC_CHECK(f, "velodyne scan ", path, ": cannot open for writing");
  size_t n = static_cast<size_t>(points.numel());
  COMAC_CHECK(std::fwrite(points.data(), sizeof(float), n, f.get()) == n, "velodyne scan ", path,
              ": write failed");
}

std::vector<uint32_t> read_labels(const std::string& path, int64_t expected_count) {
  std::vector<unsigned char> bytes = read_file_bytes(path, "label file");
  return parse_labels(bytes.data(), bytes.size(), expected_count, path);
}

std::vector<uint32_t> parse_labels(const unsigned char* data, size_t size, int64_t expected_count,
                                   const std::string& path) {
  COMAC_CHECK(size % 4 == 0, "label file ", path, ": ", size, " bytes is not a multiple of 4 (one uint32 per point)");
  const int64_t n = static_cast<int64_t>(size / 4);
  COMAC_CHECK(expected_count < 0 || n == expected_count, "label file ", path, ": ", n,
              " labels for a scan of ", expected_count, " points");
  std::vector<uint32_t> ids(static_cast<size_t>(n));
  if (n) std::memcpy(ids.data(), data, size);
  for (auto& v : ids) v &= 0xFFFFu;
  return ids;
}

void write_labels(const std::string& path, const std::vector<uint32_t>& raw_ids) {
  File f = open(path, "wb");
  COMAC_CHECK(f, "label file ", path, ": cannot open for writing");
  COMAC_CHECK(std::fwrite(raw_ids.data(), 4, raw_ids.size(), f.get()) == raw_ids.size(), "label file ", path,
              ": write failed");
}

}  // namespace comac::data::kitti
