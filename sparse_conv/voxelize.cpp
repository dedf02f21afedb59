#include "sparse_conv/voxelize.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "sparse_conv/radix_sort.h"
#include "tensor/arena.h"
#include "tensor/threads.h"

namespace comac::sparse {

void voxelize(Voxelization& out, CoordHashTable& table, const float* points, int64_t n, int64_t stride,
              const VoxelizeOptions& opt) {
  COMAC_CHECK(n >= 0 && n <= INT32_MAX, "voxelize: ", n, " points (at most 2^31 - 1)");
  COMAC_CHECK(stride >= 3, "voxelize: row stride ", stride, " < 3 (x y z first)");
  COMAC_CHECK(std::isfinite(opt.scale) && opt.scale > 0, "voxelize: scale ", opt.scale, " is not positive");
  COMAC_CHECK(opt.full_scale >= 1 && opt.full_scale - 1 <= kCoordMax, "voxelize: full_scale ", opt.full_scale,
              " outside [1, ", int64_t{kCoordMax} + 1, "]");
  COMAC_CHECK(opt.batch >= 0 && opt.batch <= kBatchMax, "voxelize: batch ", opt.batch, " outside [0, ", kBatchMax,
              "]");
  for (int a = 0; a < 3; ++a)
    COMAC_CHECK(std::isfinite(opt.offset[a]), "voxelize: offset[", a, "] = ", opt.offset[a], " is not finite");

  // In double: a float times a float is exact there, so the minimum point lands on 0 exactly
  // whether or not the compiler fuses the multiply and the subtraction (GCC does by default).
  const double scale = opt.scale;
  double lo[3] = {0, 0, 0};
  if (opt.shift_to_min && n > 0) {
    lo[0] = lo[1] = lo[2] = INFINITY;
    for (int64_t i = 0; i < n; ++i)
      for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], points[i * stride + a] * scale);
  }
  for (int a = 0; a < 3; ++a) out.shift[a] = lo[a];

  Arena& arena = thread_arena();
  Arena::Scope scope(arena);
  const size_t nn = static_cast<size_t>(std::max<int64_t>(n, 1));
  uint64_t* uniq = arena.alloc<uint64_t>(nn);
  uint64_t* scratch = arena.alloc<uint64_t>(nn);
  int32_t* slot = arena.alloc<int32_t>(nn);

  table.clear();
  table.reserve(n);  // never grows below, so the slots stay valid
  const double fs = static_cast<double>(opt.full_scale);
  int64_t dropped = 0, u = 0;
  for (int64_t i = 0; i < n; ++i) {
    const float* p = points + i * stride;
    int32_t c[3];
    bool inside = true;
    for (int a = 0; a < 3; ++a) {
      COMAC_CHECK(std::isfinite(p[a]), "voxelize: point ", i, " has a non-finite coordinate ", "xyz"[a], " = ", p[a]);
      // xMUDA's order: p * scale, - min, + offset, then the integer cast (a floor, as >= 0).
      const double f = std::floor(p[a] * scale - lo[a] + opt.offset[a]);
      if (!(f >= 0.0 && f < fs)) {
        inside = false;
        COMAC_CHECK(opt.out_of_extent != OutOfExtent::Error, "voxelize: point ", i, " (", p[0], ", ", p[1], ", ",
                    p[2], ") falls at voxel ", "xyz"[a], " = ", f, ", outside [0, ", opt.full_scale, ")");
        break;
      }
      c[a] = static_cast<int32_t>(f);
    }
    if (!inside) {
      slot[i] = -1;
      dropped++;
      continue;
    }
    bool inserted = false;
    const uint64_t key = pack_key_unchecked(opt.batch, c[0], c[1], c[2]);
    slot[i] = static_cast<int32_t>(table.insert(key, 0, &inserted));
    if (inserted) uniq[u++] = key;
  }
  radix_sort(uniq, scratch, u);
  out.keys = KeyTensor::empty({u});
  for (int64_t s = 0; s < u; ++s) {
    out.keys[s] = uniq[s];
    table.value_at(table.find_slot(uniq[s])) = static_cast<int32_t>(s);
  }
  out.num_points = n;
  out.num_voxels = u;
  out.out_of_extent = dropped;

  // Point -> voxel, and the points of each voxel by a counting sort (ascending point index).
  out.point_voxel = IntTensor::empty({n});
  out.voxel_start = IntTensor::zeros({u + 1});
  int32_t* pv = out.point_voxel.data();
  int32_t* vs = out.voxel_start.data();
  for (int64_t i = 0; i < n; ++i) {
    pv[i] = slot[i] < 0 ? -1 : table.value_at(slot[i]);
    if (pv[i] >= 0) vs[pv[i] + 1]++;
  }
  for (int64_t v = 0; v < u; ++v) vs[v + 1] += vs[v];
  out.voxel_points = IntTensor::empty({n - dropped});
  int32_t* fill = slot;  // reuse: next write position of each voxel
  std::memcpy(fill, vs, sizeof(int32_t) * static_cast<size_t>(u));
  int32_t* vp = out.voxel_points.data();
  for (int64_t i = 0; i < n; ++i)
    if (pv[i] >= 0) vp[fill[pv[i]]++] = static_cast<int32_t>(i);
}

namespace {
constexpr int64_t kVoxelChunk = 1024;
constexpr int64_t kSerialElements = 1 << 16;  // below this a copy loop is cheaper than a fork/join

void check_features(const Voxelization& v, int64_t C, const char* what) {
  COMAC_CHECK(C >= 0, what, ": negative channel count ", C);
  COMAC_CHECK(v.voxel_start.numel() == v.num_voxels + 1 && v.point_voxel.numel() == v.num_points, what,
              ": voxelization tensors do not match its counts");
}

// Lexicographic order of two feature rows by their bit patterns: a total order, so a sorted
// list of rows is the same whatever order the points came in.
bool row_less(const float* a, const float* b, int64_t C) {
  for (int64_t c = 0; c < C; ++c) {
    uint32_t x, y;
    std::memcpy(&x, a + c, 4);
    std::memcpy(&y, b + c, 4);
    if (x != y) return x < y;
  }
  return false;
}
}  // namespace

void voxel_mean_forward(float* vox, const float* feat, const Voxelization& v, int64_t C) {
  check_features(v, C, "voxel_mean_forward");
  const int64_t V = v.num_voxels, chunks = (V + kVoxelChunk - 1) / kVoxelChunk;
  const int32_t* vs = v.voxel_start.data();
  const int32_t* vp = v.voxel_points.data();
#pragma omp parallel for num_threads(comac::num_threads()) schedule(static) if (chunks > 1)
  for (int64_t ch = 0; ch < chunks; ++ch) {
    Arena& arena = thread_arena();
    const int64_t v1 = std::min(V, (ch + 1) * kVoxelChunk);
    for (int64_t i = ch * kVoxelChunk; i < v1; ++i) {
      const int32_t b = vs[i], e = vs[i + 1], cnt = e - b;
      float* dst = vox + i * C;
      if (cnt <= 2) {  // a + b == b + a: two points need no ordering
        const float* f0 = feat + static_cast<int64_t>(vp[b]) * C;
        if (cnt == 1)
          for (int64_t c = 0; c < C; ++c) dst[c] = f0[c];
        else {
          const float* f1 = feat + static_cast<int64_t>(vp[b + 1]) * C;
          for (int64_t c = 0; c < C; ++c) dst[c] = (f0[c] + f1[c]) / 2.0f;
        }
        continue;
      }
      Arena::Scope scope(arena);
      int32_t* order = arena.alloc<int32_t>(static_cast<size_t>(cnt));
      std::memcpy(order, vp + b, sizeof(int32_t) * static_cast<size_t>(cnt));
      std::sort(order, order + cnt, [&](int32_t p, int32_t q) {
        return row_less(feat + static_cast<int64_t>(p) * C, feat + static_cast<int64_t>(q) * C, C);
      });
      for (int64_t c = 0; c < C; ++c) dst[c] = 0.0f;
      for (int32_t k = 0; k < cnt; ++k) {
        const float* f = feat + static_cast<int64_t>(order[k]) * C;
        for (int64_t c = 0; c < C; ++c) dst[c] += f[c];
      }
      const float count = static_cast<float>(cnt);
      for (int64_t c = 0; c < C; ++c) dst[c] /= count;
    }
  }
}

void voxel_mean_backward(float* dfeat, const float* dvox, const Voxelization& v, int64_t C) {
  check_features(v, C, "voxel_mean_backward");
  const int64_t N = v.num_points;
  const int32_t* pv = v.point_voxel.data();
  const int32_t* vs = v.voxel_start.data();
#pragma omp parallel for num_threads(comac::num_threads()) schedule(static) if (N * C > kSerialElements)
  for (int64_t i = 0; i < N; ++i) {
    const int32_t vx = pv[i];
    if (vx < 0) continue;
    const float cnt = static_cast<float>(vs[vx + 1] - vs[vx]);
    const float* s = dvox + static_cast<int64_t>(vx) * C;
    float* d = dfeat + i * C;
    for (int64_t c = 0; c < C; ++c) d[c] += s[c] / cnt;
  }
}

void devoxelize_forward(float* out, const float* vox, const Voxelization& v, int64_t C) {
  check_features(v, C, "devoxelize_forward");
  const int64_t N = v.num_points;
  const int32_t* pv = v.point_voxel.data();
#pragma omp parallel for num_threads(comac::num_threads()) schedule(static) if (N * C > kSerialElements)
  for (int64_t i = 0; i < N; ++i) {
    float* d = out + i * C;
    if (pv[i] < 0) {
      for (int64_t c = 0; c < C; ++c) d[c] = 0.0f;
      continue;
    }
    const float* s = vox + static_cast<int64_t>(pv[i]) * C;
    for (int64_t c = 0; c < C; ++c) d[c] = s[c];
  }
}

void devoxelize_backward(float* dvox, const float* dout, const Voxelization& v, int64_t C) {
  check_features(v, C, "devoxelize_backward");
  const int64_t V = v.num_voxels;
  const int32_t* vs = v.voxel_start.data();
  const int32_t* vp = v.voxel_points.data();
#pragma omp parallel for num_threads(comac::num_threads()) schedule(static) if (V * C > kSerialElements)
  for (int64_t i = 0; i < V; ++i) {
    float* d = dvox + i * C;
    for (int32_t k = vs[i]; k < vs[i + 1]; ++k) {
      const float* s = dout + static_cast<int64_t>(vp[k]) * C;
      for (int64_t c = 0; c < C; ++c) d[c] += s[c];
    }
  }
}

}  // namespace comac::sparse
