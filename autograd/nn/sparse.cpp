#include "autograd/nn/sparse.h"

#include <cmath>

#include "autograd/ops/norm.h"
#include "sparse_conv/coords.h"

namespace comac::ag {

Tensor sparse_conv_init(int64_t volume, int64_t cin, int64_t cout, Rng& rng) {
  COMAC_CHECK(volume > 0 && cin > 0 && cout > 0, "sparse conv weight [", volume, ", ", cin, ", ", cout,
              "]: sizes must be positive");
  const float std = std::sqrt(2.0f / static_cast<float>(cin * volume));
  Tensor w = Tensor::empty({volume, cin, cout});
  for (int64_t i = 0; i < w.numel(); ++i) w[i] = rng.normal(0.0f, std);
  return w;
}

SubmanifoldConv3d::SubmanifoldConv3d(int64_t cin, int64_t cout, Rng& rng) {
  weight.init(sparse_conv_init(sparse::kSubmVolume, cin, cout, rng), ParamKind::Weight);
  register_parameter("weight", &weight);
}
SparseTensor SubmanifoldConv3d::forward(const SparseTensor& x) { return subm_conv3d(x, weight.var()); }

SparseConv3d::SparseConv3d(int64_t cin, int64_t cout, Rng& rng) {
  weight.init(sparse_conv_init(sparse::kDownVolume, cin, cout, rng), ParamKind::Weight);
  register_parameter("weight", &weight);
}
SparseTensor SparseConv3d::forward(const SparseTensor& x) { return sparse_conv3d(x, weight.var()); }

SparseDeconv3d::SparseDeconv3d(int64_t cin, int64_t cout, Rng& rng) {
  weight.init(sparse_conv_init(sparse::kDownVolume, cin, cout, rng), ParamKind::Weight);
  register_parameter("weight", &weight);
}
SparseTensor SparseDeconv3d::forward(const SparseTensor& x) { return sparse_deconv3d(x, weight.var()); }

SparseBatchNormReLU::SparseBatchNormReLU(int64_t channels, float eps, float momentum) : bn(channels, eps, momentum) {
  register_module("bn", &bn);
}
SparseTensor SparseBatchNormReLU::forward(const SparseTensor& x) {
  return x.with_features(relu(bn.forward(x.features)));
}

}  // namespace comac::ag
