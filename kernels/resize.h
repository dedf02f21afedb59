// Resizing NCHW planes to an arbitrary output size, with the source-index rules of PyTorch's
// F.interpolate(size=...):
//   nearest:  src = floor(dst * in / out) (exact integer arithmetic; an integer factor f,
//             out = f * in, gives src = dst / f)
//   bilinear: align_corners=False, src = max((dst + 0.5) * in / out - 0.5, 0) in float, taps
//             floor(src) and the next one (clamped at the edge), weights 1 - frac and frac.
// Backward kernels accumulate. Planes are N * C consecutive [H, W] images (an image [3, H, W]
// is 3 planes).
#pragma once
#include <cstdint>

namespace comac::kernels {

struct ResizeDims {
  int64_t planes = 1;  // N * C
  int64_t in_h = 1, in_w = 1, out_h = 1, out_w = 1;
};

// round(n * s), half away from zero: the output side of a view resized by s (>= 1).
int64_t resized_size(int64_t n, double s);

// y [planes, out_h, out_w] from x [planes, in_h, in_w].
void resize_nearest_forward(float* y, const float* x, const ResizeDims& d);
// dx [planes, in_h, in_w] += the sum of dy over the outputs that read each input.
void resize_nearest_backward(float* dx, const float* dy, const ResizeDims& d);
void resize_bilinear_forward(float* y, const float* x, const ResizeDims& d);
void resize_bilinear_backward(float* dx, const float* dy, const ResizeDims& d);

// Plain references: source indices computed per element, scatter-form backward (bilinear:
// accumulated in double).
void resize_nearest_forward_reference(float* y, const float* x, const ResizeDims& d);
void resize_nearest_backward_reference(float* dx, const float* dy, const ResizeDims& d);
void resize_bilinear_forward_reference(float* y, const float* x, const ResizeDims& d);
void resize_bilinear_backward_reference(float* dx, const float* dy, const ResizeDims& d);

}  // namespace comac::kernels
