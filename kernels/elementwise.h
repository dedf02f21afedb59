// Elementwise kernels on plain buffers of n floats. Backward kernels accumulate.
#pragma once
#include <cstdint>

namespace comac::kernels {

void add_forward(float* y, const float* a, const float* b, int64_t n);        // y = a + b
void sub_forward(float* y, const float* a, const float* b, int64_t n);        // y = a - b
void mul_forward(float* y, const float* a, const float* b, int64_t n);        // y = a * b
void scale_forward(float* y, const float* x, float s, int64_t n);             // y = s * x
void axpy(float* y, float a, const float* x, int64_t n);                      // y += a * x
void mul_accumulate(float* y, const float* a, const float* b, int64_t n);     // y += a * b
// Sum of n values, accumulated in double so that a long sum does not lose the small terms.
double sum(const float* x, int64_t n);
// Count of elements that are NaN or +-Inf.
int64_t count_nonfinite(const float* x, int64_t n);

}  // namespace comac::kernels
