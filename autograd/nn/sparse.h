// Sparse convolution modules (bias-free, as SparseConvNet's) and sparse BatchNorm + ReLU.
// Weights are [volume, Cin, Cout] and start as SparseConvNet's do: normal with standard
// deviation sqrt(2 / (Cin * volume)) (He initialisation over the kernel's fan-in).
#pragma once
#include "autograd/nn/batch_norm.h"
#include "autograd/nn/module.h"
#include "autograd/ops/sparse.h"
#include "tensor/random.h"

namespace comac::ag {

// 3x3x3 submanifold convolution: the output sites are the input sites.
class SubmanifoldConv3d : public Module {
 public:
  SubmanifoldConv3d(int64_t cin, int64_t cout, Rng& rng);
  SparseTensor forward(const SparseTensor& x);
  Parameter weight;  // [27, cin, cout]
};

// Kernel 2, stride 2 down-sampling convolution: level l -> l + 1.
class SparseConv3d : public Module {
 public:
  SparseConv3d(int64_t cin, int64_t cout, Rng& rng);
  SparseTensor forward(const SparseTensor& x);
  Parameter weight;  // [8, cin, cout]
};

// Its transpose: level l -> l - 1.
class SparseDeconv3d : public Module {
 public:
  SparseDeconv3d(int64_t cin, int64_t cout, Rng& rng);
  SparseTensor forward(const SparseTensor& x);
  Parameter weight;  // [8, cin, cout]
};

// BatchNorm over the feature rows, then ReLU (SparseConvNet's BatchNormReLU: eps 1e-4, running
// statistics decayed by 0.99, i.e. momentum 0.01 in PyTorch's convention).
class SparseBatchNormReLU : public Module {
 public:
  explicit SparseBatchNormReLU(int64_t channels, float eps = 1e-4f, float momentum = 0.01f);
  SparseTensor forward(const SparseTensor& x);
  BatchNorm bn;
};

// The initialisation above, for any [volume, cin, cout] weight.
Tensor sparse_conv_init(int64_t volume, int64_t cin, int64_t cout, Rng& rng);

}  // namespace comac::ag
