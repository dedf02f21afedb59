#include "comac/methods/lame/knn_graph.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "tensor/error.h"
#include "tensor/threads.h"

namespace comac::methods {

namespace {
// Candidates kept sorted by (squared distance, index); at most k of them.
struct TopK {
  double d2[64];
  int32_t idx[64];
  int64_t count = 0, k = 0;
  void offer(double d, int32_t j) {
    if (count == k && !(d < d2[k - 1] || (d == d2[k - 1] && j < idx[k - 1]))) return;
    int64_t p = count < k ? count++ : k - 1;
    while (p > 0 && (d < d2[p - 1] || (d == d2[p - 1] && j < idx[p - 1]))) {
      d2[p] = d2[p - 1];
      idx[p] = idx[p - 1];
      --p;
    }
    d2[p] = d;
    idx[p] = j;
  }
};

double dist2(const float* a, const float* b) {
  const double dx = static_cast<double>(a[0]) - b[0], dy = static_cast<double>(a[1]) - b[1],
               dz = static_cast<double>(a[2]) - b[2];
  return dx * dx + dy * dy + dz * dz;
}

void check_points(const Tensor& points, int64_t k, const char* what) {
  COMAC_CHECK(points.dim() == 2 && points.size(1) >= 3, what, ": points shape ", points.shape().str(),
              ", expected [N, >= 3]");
  COMAC_CHECK(k >= 1 && k <= 64, what, ": k = ", k, " outside [1, 64]");
}
}  // namespace

void KnnSearch::build(KnnGraph& g, const Tensor& points, int64_t k, double cell) {
  check_points(points, k, "knn search");
  COMAC_CHECK(cell > 0 && std::isfinite(cell), "knn search: cell size ", cell, " must be positive");
  const int64_t n = points.size(0), stride = points.size(1);
  g.n = n;
  g.k = std::min<int64_t>(k, std::max<int64_t>(n - 1, 0));
  g.neighbours = IntTensor::empty({n, g.k});
  if (g.k == 0) return;
  sparse::VoxelizeOptions vo;
  vo.scale = static_cast<float>(1.0 / cell);
  vo.full_scale = 1 << 16;  // ring offsets stay inside the key's coordinate range (2^17)
  vo.shift_to_min = true;
  vo.out_of_extent = sparse::OutOfExtent::Error;
  sparse::voxelize(vox_, table_, points.data(), n, stride, vo);
  int32_t extent = 0;
  for (int64_t v = 0; v < vox_.num_voxels; ++v) {
    const sparse::Coord c = sparse::unpack_key(vox_.keys[v]);
    extent = std::max({extent, c.x, c.y, c.z});
  }
  const float* P = points.data();
  const int32_t* pv = vox_.point_voxel.data();
  const int32_t* vs = vox_.voxel_start.data();
  const int32_t* vp = vox_.voxel_points.data();
  const uint64_t* keys = vox_.keys.data();
  const sparse::CoordHashTable& table = table_;
  const int64_t kk = g.k;
  int32_t* out = g.neighbours.data();
#pragma omp parallel for num_threads(comac::num_threads()) schedule(dynamic, 64)
  for (int64_t i = 0; i < n; ++i) {
    TopK top;
    top.k = kk;
    const float* pi = P + i * stride;
    const sparse::Coord c = sparse::unpack_key(keys[pv[i]]);
    auto visit = [&](int32_t dx, int32_t dy, int32_t dz) {
      const int32_t v = table.find(sparse::pack_key_unchecked(0, c.x + dx, c.y + dy, c.z + dz));
      if (v < 0) return;
      for (int32_t q = vs[v]; q < vs[v + 1]; ++q) {
        const int32_t j = vp[q];
        if (j != i) top.offer(dist2(pi, P + static_cast<int64_t>(j) * stride), j);
      }
    };
    for (int32_t r = 0;; ++r) {
      // The cells at Chebyshev distance exactly r: the two z faces of full (x, y) squares,
      // plus the full z columns on the square's border.
      for (int32_t dx = -r; dx <= r; ++dx)
        for (int32_t dy = -r; dy <= r; ++dy) {
          if (dx == -r || dx == r || dy == -r || dy == r) {
            for (int32_t dz = -r; dz <= r; ++dz) visit(dx, dy, dz);
          } else {
            visit(dx, dy, -r);
            if (r > 0) visit(dx, dy, r);
          }
        }
      if (r >= extent) break;  // every occupied cell has been visited
      // Unvisited points lie farther than r * cell; a small margin covers rounding.
      if (top.count == kk) {
        const double bound = r * cell * (1.0 - 1e-9);
        if (top.d2[kk - 1] < bound * bound) break;
      }
    }
    for (int64_t j = 0; j < kk; ++j) out[i * kk + j] = top.idx[j];
  }
}

void knn_graph_reference(KnnGraph& g, const Tensor& points, int64_t k) {
  check_points(points, k, "knn reference");
  const int64_t n = points.size(0), stride = points.size(1);
  g.n = n;
  g.k = std::min<int64_t>(k, std::max<int64_t>(n - 1, 0));
  g.neighbours = IntTensor::empty({n, g.k});
  std::vector<std::pair<double, int32_t>> all;
  for (int64_t i = 0; i < n; ++i) {
    all.clear();
    for (int64_t j = 0; j < n; ++j)
      if (j != i) all.push_back({dist2(points.data() + i * stride, points.data() + j * stride), static_cast<int32_t>(j)});
    std::sort(all.begin(), all.end());
    for (int64_t j = 0; j < g.k; ++j) g.neighbours[i * g.k + j] = all[static_cast<size_t>(j)].second;
  }
}

}  // namespace comac::methods
