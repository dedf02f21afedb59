#include "comac/data/io/ply.h"

#include <cstdio>
#include <cstring>
#include <memory>

#include "tensor/error.h"

namespace comac::data {

void write_ply(const std::string& path, const Tensor& points, const std::vector<Rgb8>& colours,
               const IntTensor& labels) {
  COMAC_CHECK(points.defined() && points.dim() == 2 && points.size(1) == 4, "PLY ", path,
              ": points must be [N, 4], got ", points.defined() ? points.shape().str() : "undefined");
  const int64_t n = points.size(0);
  COMAC_CHECK(static_cast<int64_t>(colours.size()) == n, "PLY ", path, ": ", colours.size(),
              " colours for ", n, " points");
  COMAC_CHECK(!labels.defined() || labels.numel() == n, "PLY ", path, ": ", labels.numel(),
              " labels for ", n, " points");
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "wb"), &std::fclose);
  COMAC_CHECK(f, "PLY ", path, ": cannot open for writing");
  std::fprintf(f.get(),
               "ply\nformat binary_little_endian 1.0\ncomment comac point cloud (LiDAR frame, metres)\n"
               "element vertex %lld\nproperty float x\nproperty float y\nproperty float z\n"
               "property float intensity\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
               "property int label\nend_header\n",
               static_cast<long long>(n));
  // One record: 4 floats, 3 bytes, 1 int = 23 bytes (the platform is little-endian).
  std::vector<unsigned char> buf(static_cast<size_t>(n) * 23);
  for (int64_t i = 0; i < n; ++i) {
    unsigned char* r = buf.data() + 23 * i;
    std::memcpy(r, points.data() + 4 * i, 16);
    r[16] = colours[i].r;
    r[17] = colours[i].g;
    r[18] = colours[i].b;
    int32_t l = labels.defined() ? labels[i] : -100;
    std::memcpy(r + 19, &l, 4);
  }
  COMAC_CHECK(std::fwrite(buf.data(), 1, buf.size(), f.get()) == buf.size(), "PLY ", path,
              ": write failed");
}

}  // namespace comac::data
