#include "comac/models/unet_scn.h"

#include <string>

namespace comac::models {

std::vector<int64_t> unet_scn_planes(int64_t m, int levels) {
  COMAC_CHECK(m > 0 && levels >= 1, "UNetSCN: m = ", m, " and levels = ", levels, " must be positive");
  std::vector<int64_t> p;
  for (int l = 0; l < levels; ++l) p.push_back((l + 1) * m);
  return p;
}

ScnBlock::ScnBlock(int64_t a, int64_t b, Rng& rng) : bnrelu(a), conv(a, b, rng) {
  register_module("bn", &bnrelu);
  register_module("conv", &conv);
}
ag::SparseTensor ScnBlock::forward(const ag::SparseTensor& x) { return conv.forward(bnrelu.forward(x)); }

ScnUNetLevel::ScnUNetLevel(const std::vector<int64_t>& planes, size_t index, int reps, Rng& rng) {
  COMAC_CHECK(reps >= 1, "UNetSCN: reps = ", reps, " must be at least 1");
  const int64_t a = planes[index];
  for (int r = 0; r < reps; ++r) {
    pre_.push_back(std::make_unique<ScnBlock>(a, a, rng));
    register_module("pre" + std::to_string(r), pre_.back().get());
  }
  if (index + 1 < planes.size()) {
    const int64_t b = planes[index + 1];
    down_bn_ = std::make_unique<ag::SparseBatchNormReLU>(a);
    down_ = std::make_unique<ag::SparseConv3d>(a, b, rng);
    inner_ = std::make_unique<ScnUNetLevel>(planes, index + 1, reps, rng);
    up_bn_ = std::make_unique<ag::SparseBatchNormReLU>(b);
    up_ = std::make_unique<ag::SparseDeconv3d>(b, a, rng);
    register_module("down_bn", down_bn_.get());
    register_module("down", down_.get());
    register_module("inner", inner_.get());
    register_module("up_bn", up_bn_.get());
    register_module("up", up_.get());
    for (int r = 0; r < reps; ++r) {
      post_.push_back(std::make_unique<ScnBlock>(r == 0 ? 2 * a : a, a, rng));
      register_module("post" + std::to_string(r), post_.back().get());
    }
  }
}

ag::SparseTensor ScnUNetLevel::forward(const ag::SparseTensor& in) {
  ag::SparseTensor x = in;
  for (auto& b : pre_) x = b->forward(x);
  if (!inner_) return x;
  ag::SparseTensor y = down_->forward(down_bn_->forward(x));
  y = inner_->forward(y);
  y = up_->forward(up_bn_->forward(y));
  x = ag::join_features(x, y);
  for (auto& b : post_) x = b->forward(x);
  return x;
}

UNetSCN::UNetSCN(const UNetSCNConfig& cfg, Rng& rng)
    : cfg_(cfg),
      input_conv_(cfg.in_channels, cfg.m, rng),
      unet_(unet_scn_planes(cfg.m, cfg.levels), 0, cfg.reps, rng),
      output_bnrelu_(cfg.m) {
  COMAC_CHECK(cfg.levels <= sparse::MapCache::kMaxLevels, "UNetSCN: ", cfg.levels, " levels, at most ",
              sparse::MapCache::kMaxLevels);
  register_module("input_conv", &input_conv_);
  register_module("unet", &unet_);
  register_module("output_bn", &output_bnrelu_);
}

ag::Var UNetSCN::forward(const ag::Var& point_features, const sparse::Voxelization& vox, sparse::MapCache& maps) {
  COMAC_CHECK(point_features.defined() && point_features.dim() == 2 && point_features.size(1) == cfg_.in_channels,
              "UNetSCN: point features must be [N, ", cfg_.in_channels, "]");
  COMAC_CHECK(vox.num_voxels > 0 && point_features.size(0) == vox.num_points, "UNetSCN: ", point_features.size(0),
              " point features on a voxelization of ", vox.num_points, " points in ", vox.num_voxels,
              " voxels (Net3D handles empty clouds)");
  ag::SparseTensor x = ag::sparse_input(point_features, vox, maps);
  x = input_conv_.forward(x);
  x = unet_.forward(x);
  x = output_bnrelu_.forward(x);
  return ag::sparse_output(x, vox);
}

}  // namespace comac::models
