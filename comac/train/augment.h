// Source pre-training augmentations, as xMUDA (semantic_kitti_dataloader.py,
// augmentation_3d.py) and the paper's appendix:
//   2D: bottom crop (random left), colour jitter (brightness, contrast, saturation 0.4),
//       horizontal flip p 0.5 (col' = W - 1 - col)
//   3D: R = I + N(0,1) * 0.1, flip y p 0.5, R = R * Rz(theta), theta ~ U(0, 2 pi), points * R
//       (row vectors); random translation inside the voxel extent.
#pragma once
#include "comac/data/frame.h"
#include "tensor/random.h"

namespace comac::train {

struct Augment2D {
  int64_t crop_w = 0, crop_h = 0;  // 0: no crop
  float hflip = 0.5f;
  float jitter = 0.4f;             // brightness, contrast and saturation factors in [1-j, 1+j]
};

struct Augment3D {
  float rotation_noise = 0.1f;
  float flip_y = 0.5f;
  bool rotate_z = true;
  bool translate = true;  // offset drawn by the caller against the extent (see augment_points)
};

// Crop, flip and jitter a frame (image, label image, points' pixels). Points dropped by the
// crop are dropped from points, pixels and labels alike.
data::Frame augment_frame_2d(const data::Frame& in, const Augment2D& a, Rng& rng);
// Colour jitter of an image [3, H, W] in place (brightness, contrast, saturation; order fixed).
void color_jitter(Tensor& image, float strength, Rng& rng);
// Rotated / flipped copy of points [N, C>=3] (columns beyond 3 kept as they are).
Tensor augment_points(const Tensor& points, const Augment3D& a, Rng& rng);
// A random translation (voxel units) that keeps the cloud inside [0, full_scale): xMUDA's
// clip(full_scale - extent - 0.001, 0) * U(0,1)^3, per axis.
void random_offset(float offset[3], const Tensor& points, float scale, int64_t full_scale, Rng& rng);

}  // namespace comac::train
