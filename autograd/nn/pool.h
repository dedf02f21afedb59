// MaxPool2d (no parameters): ResNet's 3x3 / 2 / 1 stem pool by default.
#pragma once
#include "autograd/nn/module.h"
#include "autograd/ops/pool.h"

namespace comac::ag {

class MaxPool2d : public Module {
 public:
  explicit MaxPool2d(int64_t kernel = 3, int64_t stride = 2, int64_t padding = 1)
      : args(MaxPoolArgs::square(kernel, stride, padding)) {}
  Var forward(const Var& x) const { return max_pool2d(x, args); }
  MaxPoolArgs args;
};

}  // namespace comac::ag
