// Guarded output buffers for the conv kernel tests: the tensor under test sits between two
// runs of a NaN sentinel with a distinctive payload, so a write outside the output (or a
// kernel that left part of it unwritten, when the interior starts as sentinel too) is seen.
#pragma once
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>

#include "tests/support/test_support.h"

namespace comac::test {

class Guarded {
 public:
  static constexpr int64_t kGuard = 67;  // odd, so a vectorised overrun still lands in it
  // init == nullptr: the interior is sentinel too (kernels that overwrite must write all of
  // it); otherwise it starts as a copy of *init (kernels that accumulate).
  Guarded(const Shape& s, const Tensor* init)
      : buf_(Tensor::empty({s.numel() + 2 * kGuard})), shape_(s) {
    for (int64_t i = 0; i < buf_.numel(); ++i) buf_[i] = sentinel();
    if (init) std::memcpy(data(), init->data(), sizeof(float) * init->numel());
  }
  float* data() { return buf_.data() + kGuard; }
  Tensor interior() { return Tensor::wrap(data(), shape_).clone(); }
  bool guards_intact() const {
    const float s = sentinel();
    const int64_t n = shape_.numel();
    for (int64_t i = 0; i < kGuard; ++i)
      if (std::memcmp(&buf_[i], &s, 4) != 0 || std::memcmp(&buf_[kGuard + n + i], &s, 4) != 0) return false;
    return true;
  }
  static float sentinel() {
    const uint32_t bits = 0x7fc0beefu;  // a quiet NaN no arithmetic produces
    float f;
    std::memcpy(&f, &bits, 4);
    return f;
  }

 private:
  Tensor buf_;
  Shape shape_;
};

}  // namespace comac::test
