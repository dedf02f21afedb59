// Per-pixel reads of an NCHW feature map (see kernels/gather.h).
#pragma once
#include "autograd/var.h"

namespace comac::ag {

// x [1, C, H, W], pixels [M, 2] (int32 row, col; each inside the image, else a comac::Error
// naming the point) -> [M, C]. The 2D network's features at each LiDAR point.
Var gather_pixels(const Var& x, const IntTensor& pixels);
// x [N, C, H, W] -> [N * H * W, C], one row per pixel (dense per-pixel losses).
Var nchw_to_rows(const Var& x);

}  // namespace comac::ag
