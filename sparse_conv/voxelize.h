// Voxelization as xMUDA does it, and the input / output layers' kernels.
//
// voxelize: c = floor(p * scale - shift + offset) per axis (in double), where shift is the per-axis
// minimum of p * scale over the cloud (shift_to_min, xMUDA's "points -= points.min(0)") or 0,
// and offset an extra translation (xMUDA's random one in training). A point is kept when
// 0 <= c < full_scale on every axis (xMUDA's receptive field). Policy for the others: with
// OutOfExtent::Drop (default, what xMUDA does) they get voxel -1, are counted in
// out_of_extent, and the output layer gives them a zero row; with OutOfExtent::Error the
// first one is a comac::Error naming it. A coordinate is never wrapped or clamped. A point
// with a NaN or infinite coordinate is always an error.
//
// Voxels are numbered in ascending key order (the sites of level 0); voxel_points lists the
// points of each voxel (CSR, ascending point index).
//
// Input layer (SparseConvNet InputLayer mode 4): a voxel's feature is the mean of the
// features of its points. Sums run in a canonical order (the points' feature rows sorted by
// their bit patterns), so permuting the input points permutes nothing in the result.
// Output layer: each kept point gets its voxel's feature row.
#pragma once
#include <cstdint>

#include "sparse_conv/coords.h"
#include "sparse_conv/hash_table.h"
#include "tensor/tensor.h"

namespace comac::sparse {

enum class OutOfExtent { Drop, Error };

struct VoxelizeOptions {
  float scale = 20.0f;          // voxels per metre (5 cm)
  int64_t full_scale = 4096;    // extent of the grid on each axis
  bool shift_to_min = true;     // subtract the per-axis minimum of p * scale
  float offset[3] = {0, 0, 0};  // added after the shift (xMUDA's random translation)
  int32_t batch = 0;            // batch index of every voxel
  OutOfExtent out_of_extent = OutOfExtent::Drop;
};

struct Voxelization {
  KeyTensor keys;          // [V] voxel keys, ascending
  IntTensor point_voxel;   // [N] voxel of each point, -1 for a dropped point
  IntTensor voxel_start;   // [V + 1]
  IntTensor voxel_points;  // [kept]: points of voxel v at [voxel_start[v], voxel_start[v+1])
  int64_t num_points = 0, num_voxels = 0, out_of_extent = 0;
  double shift[3] = {0, 0, 0};  // the per-axis minimum subtracted (voxel units)
};

// points: n rows of `stride` floats, x y z first. `table` is scratch, left holding
// key -> voxel index for every voxel (MapCache::reset can take it over).
void voxelize(Voxelization& out, CoordHashTable& table, const float* points, int64_t n, int64_t stride,
              const VoxelizeOptions& opt = {});

// vox [V, C] = mean of feat [N, C] over each voxel's points.
void voxel_mean_forward(float* vox, const float* feat, const Voxelization& v, int64_t C);
// dfeat [N, C] += dvox [V, C] / count of the point's voxel (dropped points get nothing).
void voxel_mean_backward(float* dfeat, const float* dvox, const Voxelization& v, int64_t C);
// out [N, C] = vox row of each point's voxel (zero for a dropped point).
void devoxelize_forward(float* out, const float* vox, const Voxelization& v, int64_t C);
// dvox [V, C] += sum of dout over each voxel's points.
void devoxelize_backward(float* dvox, const float* dout, const Voxelization& v, int64_t C);

}  // namespace comac::sparse
