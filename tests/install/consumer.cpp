#include <cstdio>
#include "comac/version.h"
#include "kernels/gemm.h"
#include "tensor/tensor.h"
int main() {
  comac::Tensor a = comac::Tensor::full({2, 2}, 1.0f), c = comac::Tensor::empty({2, 2});
  comac::kernels::gemm(c.data(), a.data(), a.data(), {.M = 2, .N = 2, .K = 2});
  std::printf("comac %s: %g\n", comac::version(), c[0]);
  return c[0] == 2.0f ? 0 : 1;
}
