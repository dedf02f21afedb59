// conv2d(concat(skip, relu(batch_norm(x))), w, bias), skip optional, without storing
// relu(batch_norm(x)): the conv reads x through a per-channel pre-op (kernels/conv2d.h ConvInput)
// and the backward recomputes the ReLU mask from x (kernels/bn_relu.h). The ResNet block's
// second conv (no skip) and the UNet decoder's conv of concat(skip, up), up being the BN +
// ReLU of the transposed conv: one activation per use fewer kept for backward.
#pragma once
#include "autograd/ops/norm.h"

namespace comac::ag {

// skip: undefined or [N, Cs, H, W]; x: [N, C, H, W]; gamma, beta: [C] (either may be
// undefined); running statistics and modes as batch_norm; w: [Co, Cs + C, Kh, Kw].
Var conv2d_bn_relu_input(const Var& skip, const Var& x, const Var& gamma, const Var& beta, Tensor& running_mean,
                         Tensor& running_var, const BatchNormArgs& args, const Var& w, const Var& bias,
                         int64_t stride = 1, int64_t pad = 1);

// The same conv (stride 1) evaluated only at the pixels [M, 2] (int32 row, col inside the map)
// -> [M, Co] (kernels/conv2d.h, a pixel list): the UNet's last conv, read out at the LiDAR points only.
// The batch norm's statistics are still those of the whole map x.
Var conv2d_bn_relu_input_at(const Var& skip, const Var& x, const Var& gamma, const Var& beta, Tensor& running_mean,
                            Tensor& running_var, const BatchNormArgs& args, const Var& w, const Var& bias,
                            const IntTensor& pixels, int64_t pad = 1);

}  // namespace comac::ag
