#include "comac/methods/latte/st_voxels.h"

#include <cmath>
#include <cstring>

#include "kernels/latte/class_percentile.h"
#include "kernels/latte/reproject.h"
#include "kernels/latte/voxel_average.h"
#include "sparse_conv/coords.h"
#include "tensor/error.h"

namespace comac::methods {

namespace {

// The window's rows side by side, the current frame's first: points moved into the current
// frame with its range mask, and each modality's teacher softmax.
struct WindowCloud {
  Tensor xyz;                  // [M, 3]
  BasicTensor<uint8_t> keep;   // [M]
  Tensor prob[2];              // [M, K]
};

WindowCloud gather_window(const data::Frame& f, const Tensor prob[2], const LatteWindow& window, float range) {
  const int64_t n = f.num_points(), K = prob[1].size(1);
  int64_t M = n;
  for (const WindowFrame& w : window.past()) M += w.points.size(0);
  WindowCloud c{Tensor::empty({M, 3}), BasicTensor<uint8_t>::empty({M}), {Tensor::empty({M, K}), Tensor::empty({M, K})}};
  auto add = [&](int64_t at, const Tensor& points, const data::Mat44& T, const Tensor* p) {
    const int64_t rows = points.size(0);
    kernels::reproject_points(c.xyz.data() + 3 * at, c.keep.data() + at, points.data(), rows, 4, T.data(), range);
    for (int m = 0; m < 2; ++m)
      std::memcpy(c.prob[m].data() + at * K, p[m].data(), sizeof(float) * static_cast<size_t>(rows * K));
    return at + rows;
  };
  int64_t at = add(0, f.points, data::mat44_identity(), prob);
  const data::Mat44 current_from_world = data::affine_inverse(f.pose, "latte: the frame's ego pose");
  for (const WindowFrame& w : window.past()) {
    const Tensor p[2] = {w.prob2d, w.prob3d};
    at = add(at, w.points, data::mul44(current_from_world, w.pose), p);
  }
  return c;
}

// Voxel of each kept row by first appearance (-1: beyond the range): cells of `voxel` metres,
// keys through the sparse engine's packing and hash table.
int64_t assign_voxels(IntTensor& point_voxel, sparse::CoordHashTable& table, const WindowCloud& c, double voxel) {
  const int64_t M = c.xyz.size(0);
  point_voxel = IntTensor::empty({M});
  table.clear();
  table.reserve(M);
  int32_t V = 0;
  for (int64_t i = 0; i < M; ++i) {
    if (!c.keep[i]) {
      point_voxel[i] = -1;
      continue;
    }
    const float* q = c.xyz.data() + 3 * i;
    auto cell = [voxel](float v) { return static_cast<int32_t>(std::floor(static_cast<double>(v) / voxel)); };
    bool inserted = false;
    const int64_t slot = table.insert(sparse::pack_key_unchecked(0, cell(q[0]), cell(q[1]), cell(q[2])), V, &inserted);
    if (inserted) ++V;
    point_voxel[i] = table.value_at(slot);
  }
  return V;
}

}  // namespace

void build_st_voxels(StVoxels& out, sparse::CoordHashTable& table, const data::Frame& f, const Tensor prob[2],
                     const LatteWindow& window, const StVoxelOptions& o, StageTimer& timer) {
  const int64_t n = f.num_points(), K = prob[1].size(1);
  WindowCloud cloud;
  {
    StageTimer::Scope sc(timer, "window re-projection");
    cloud = gather_window(f, prob, window, static_cast<float>(o.range));
  }
  {
    StageTimer::Scope sc(timer, "ST voxels");
    IntTensor point_voxel;
    const int64_t V = assign_voxels(point_voxel, table, cloud, o.voxel);
    const int64_t M = point_voxel.numel();
    IntTensor start = IntTensor::empty({V + 1}), points = IntTensor::empty({M});
    kernels::voxel_point_lists(start.data(), points.data(), point_voxel.data(), M, V);
    out.voxels = V;
    out.current_voxel = IntTensor::empty({n});
    std::memcpy(out.current_voxel.data(), point_voxel.data(), sizeof(int32_t) * static_cast<size_t>(n));
    for (int m = 0; m < 2; ++m) {
      Tensor h = Tensor::empty({M});
      kernels::normalized_entropy(h.data(), cloud.prob[m].data(), M, K);
      out.prob[m] = Tensor::empty({V, K});
      out.entropy[m] = Tensor::empty({V});
      kernels::voxel_average(out.prob[m].data(), out.entropy[m].data(), cloud.prob[m].data(), h.data(), start.data(),
                             points.data(), V, K);
      out.point_entropy[m] = Tensor::empty({n});
      std::memcpy(out.point_entropy[m].data(), h.data(), sizeof(float) * static_cast<size_t>(n));
    }
  }
  {
    StageTimer::Scope sc(timer, "entropy filter");
    IntTensor cls = IntTensor::empty({out.voxels});
    std::vector<double> threshold(static_cast<size_t>(K));
    for (int m = 0; m < 2; ++m) {
      kernels::row_argmax(cls.data(), out.prob[m].data(), out.voxels, K);
      out.reliable[m] = BasicTensor<uint8_t>::empty({out.voxels});
      kernels::class_percentile_filter(out.reliable[m].data(), threshold.data(), out.entropy[m].data(), cls.data(),
                                       out.voxels, K, o.percentile);
    }
  }
}

}  // namespace comac::methods
