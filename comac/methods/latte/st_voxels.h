// Latte's spatial-temporal voxels of one frame: the window's points moved into the current
// frame with the ego poses (kernels/latte/reproject.h), the current frame's and the window's
// points within the range voxelised together through one coordinate hash table (a current
// point and a window point in the same cell get the same voxel: that is the matching, with
// no all-pairs comparison), then per modality each voxel's mean softmax and ST entropy and
// the per-class percentile filter (kernels/latte/).
#pragma once
#include "comac/methods/latte/latte_window.h"
#include "comac/util/stage_timer.h"
#include "sparse_conv/hash_table.h"

namespace comac::methods {

struct StVoxelOptions {
  double voxel = 0.2;       // metres
  double range = 40.0;      // metres from the current sensor
  double percentile = 0.9;  // per-class quantile of ST entropy kept
};

struct StVoxels {
  int64_t voxels = 0;
  IntTensor current_voxel;              // [n] each current point's voxel, -1 beyond the range
  Tensor point_entropy[2];              // [n] each current point's own normalised entropy
  Tensor prob[2];                       // [V, K] mean teacher softmax per modality
  Tensor entropy[2];                    // [V] ST entropy per modality
  BasicTensor<uint8_t> reliable[2];     // [V] ST entropy within its class's percentile
};

// prob[m] [n, K]: the teacher's softmax of the current frame (both modalities). Stages
// "window re-projection", "ST voxels", "entropy filter" on `timer`. `table` is scratch.
void build_st_voxels(StVoxels& out, sparse::CoordHashTable& table, const data::Frame& f, const Tensor prob[2],
                     const LatteWindow& window, const StVoxelOptions& o, StageTimer& timer);

}  // namespace comac::methods
