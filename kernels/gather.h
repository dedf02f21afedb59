// Per-pixel reads of a feature map and the layout change that dense per-pixel losses need.
//
// gather_pixels: x [C, H, W] (one image of an NCHW batch) and pixel coordinates pix [M, 2]
// (row, col) -> y [M, C], y[m, c] = x[c, row_m, col_m]. The 2D network reads its features at
// each LiDAR point's pixel. The backward scatter-adds; several points may share a pixel, so it
// runs in parallel over channels (each thread owns whole planes) and in point order inside a
// plane: deterministic, no atomics, the same at any thread count.
//
// nchw_to_rows: x [N, C, H, W] -> y [N * H * W, C] (pixel-major rows), a blocked transpose.
#pragma once
#include <cstdint>

namespace comac::kernels {

// Throws a comac::Error naming the point, its pixel and the image size for a pixel outside
// [0, H) x [0, W).
void check_pixels(const int32_t* pix, int64_t M, int64_t H, int64_t W);

// y [M, C] from x [C, H, W]; pix [M, 2] checked by check_pixels.
void gather_pixels_forward(float* y, const float* x, const int32_t* pix, int64_t M, int64_t C, int64_t H,
                           int64_t W);
// dx [C, H, W] += scatter of dy [M, C].
void gather_pixels_backward(float* dx, const float* dy, const int32_t* pix, int64_t M, int64_t C, int64_t H,
                            int64_t W);

// y [N * HW, C] from x [N, C, HW]; backward dx [N, C, HW] += dy transposed back.
void nchw_to_rows_forward(float* y, const float* x, int64_t N, int64_t C, int64_t HW);
void nchw_to_rows_backward(float* dx, const float* dy, int64_t N, int64_t C, int64_t HW);

void gather_pixels_forward_reference(float* y, const float* x, const int32_t* pix, int64_t M, int64_t C, int64_t H,
                                     int64_t W);
void gather_pixels_backward_reference(float* dx, const float* dy, const int32_t* pix, int64_t M, int64_t C,
                                      int64_t H, int64_t W);
void nchw_to_rows_forward_reference(float* y, const float* x, int64_t N, int64_t C, int64_t HW);
void nchw_to_rows_backward_reference(float* dx, const float* dy, int64_t N, int64_t C, int64_t HW);

}  // namespace comac::kernels
