// Resizing NCHW tensors (F.interpolate semantics, see kernels/resize.h): differentiable ops
// for the networks, and a plain tensor resize for the 2D augmentation views.
#pragma once
#include "autograd/var.h"

namespace comac::ag {

// x [N, C, H, W] -> [N, C, out_h, out_w].
Var resize_nearest(const Var& x, int64_t out_h, int64_t out_w);
// Nearest upsampling by an integer factor: [N, C, f H, f W].
Var upsample_nearest(const Var& x, int64_t factor);
// Bilinear, align_corners=False.
Var resize_bilinear(const Var& x, int64_t out_h, int64_t out_w);

// A view of an image [C, H, W] or [N, C, H, W] resized bilinearly by s to (round(H s),
// round(W s)) (CoMAC's 2D views: s in {0.5, 0.625, 0.75, 0.875}). No autograd: the views are
// inputs.
Tensor resize_image_bilinear(const Tensor& image, double s);
Tensor resize_image_bilinear(const Tensor& image, int64_t out_h, int64_t out_w);

}  // namespace comac::ag
