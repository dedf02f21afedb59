// A consumer of comac::comac (everything): a kernel call, and after register_all() the
// methods and the simulator of the other libraries are there.
#include <algorithm>
#include <cstdio>

#include "comac/data/simulator_hook.h"
#include "comac/methods/method.h"
#include "comac/register_all.h"
#include "comac/version.h"
#include "kernels/gemm.h"
#include "tensor/tensor.h"
int main() {
  comac::Tensor a = comac::Tensor::full({2, 2}, 1.0f), c = comac::Tensor::empty({2, 2});
  comac::kernels::gemm(c.data(), a.data(), a.data(), {.M = 2, .N = 2, .K = 2});
  comac::register_all();
  const auto names = comac::methods::method_names();
  const bool lame = std::find(names.begin(), names.end(), "lame") != names.end();
  const bool sim = comac::data::simulator_embree_isa() != "none";
  std::printf("comac %s: %g, lame %s, simulator %s\n", comac::version(), c[0], lame ? "registered" : "MISSING",
              sim ? "registered" : "MISSING");
  return c[0] == 2.0f && lame && sim ? 0 : 1;
}
