#include "kernels/latte/reproject.h"

#include <cmath>

#include "tensor/threads.h"
#include "tensor/work_counter.h"

namespace comac::kernels {

// The roofline: 9 multiply-adds of the transform and 5 FLOPs of the squared range per point;
// the three coordinates read, three written, the mask written (a byte, counted as a quarter).
void reproject_points(float* out, uint8_t* keep, const float* points, int64_t n, int64_t stride, const double* T,
                      float range) {
  work::Count counted({n * 23, n * (6 * work::kFloat + 1)});
  const double r2 = static_cast<double>(range) * range;
#pragma omp parallel for num_threads(comac::threads_for(n * 16)) schedule(static)
  for (int64_t i = 0; i < n; ++i) {
    const double x = points[i * stride], y = points[i * stride + 1], z = points[i * stride + 2];
    double q[3];
    for (int r = 0; r < 3; ++r) q[r] = T[4 * r] * x + T[4 * r + 1] * y + T[4 * r + 2] * z + T[4 * r + 3];
    for (int r = 0; r < 3; ++r) out[3 * i + r] = static_cast<float>(q[r]);
    keep[i] = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] <= r2 ? 1 : 0;
  }
}

void reproject_points_reference(float* out, uint8_t* keep, const float* points, int64_t n, int64_t stride,
                                const double* T, float range) {
  for (int64_t i = 0; i < n; ++i) {
    const double h[4] = {points[i * stride], points[i * stride + 1], points[i * stride + 2], 1.0};
    double q[3] = {0, 0, 0};
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) q[r] += T[4 * r + c] * h[c];
    for (int r = 0; r < 3; ++r) out[3 * i + r] = static_cast<float>(q[r]);
    keep[i] = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]) <= range ? 1 : 0;
  }
}

}  // namespace comac::kernels
