// xMUDA's 3D network, UNetSCN (xmuda/models/scn_unet.py over SparseConvNet's UNet):
//   InputLayer (mode 4: mean of the points of a voxel) -> SubM 3x3x3 (in -> m)
//   -> UNet(reps, planes m, 2m, ..., L*m; VGG blocks) -> BatchNorm + ReLU (m) -> OutputLayer.
// A UNet level of `a` planes: reps blocks [BN + ReLU, SubM a -> a]; unless it is the last,
// the identity joined (channel concat) with [BN + ReLU, Conv a -> b (k2 s2), next level,
// BN + ReLU, Deconv b -> a (k2 s2)], then reps blocks (2a -> a first). No conv bias; BN eps
// 1e-4, momentum 0.01 (SparseConvNet's 0.99 decay). The input feature is 1 per point.
// A pure backbone: the caller (models::Net3D, the one owner of the voxelization, the kernel
// maps and the heads) gives the voxelised sites and maps; forward() returns per-point
// features [N, m].
#pragma once
#include <memory>
#include <vector>

#include "autograd/nn/sparse.h"
#include "sparse_conv/voxelize.h"

namespace comac::models {

struct UNetSCNConfig {
  int64_t in_channels = 1;
  int64_t m = 16;          // planes of the first level; level l has (l + 1) * m
  int levels = 7;          // xMUDA: 7 (planes 16, 32, ..., 112)
  int reps = 1;            // blocks per level side
  sparse::VoxelizeOptions voxelize;  // scale 20, full_scale 4096; applied by Net3D
};

// One block: BN + ReLU, then SubM a -> b.
class ScnBlock : public ag::Module {
 public:
  ScnBlock(int64_t a, int64_t b, Rng& rng);
  ag::SparseTensor forward(const ag::SparseTensor& x);
  ag::SparseBatchNormReLU bnrelu;
  ag::SubmanifoldConv3d conv;
};

// The UNet from level `index` of `planes` down.
class ScnUNetLevel : public ag::Module {
 public:
  ScnUNetLevel(const std::vector<int64_t>& planes, size_t index, int reps, Rng& rng);
  ag::SparseTensor forward(const ag::SparseTensor& x);

 private:
  std::vector<std::unique_ptr<ScnBlock>> pre_, post_;
  std::unique_ptr<ag::SparseBatchNormReLU> down_bn_, up_bn_;
  std::unique_ptr<ag::SparseConv3d> down_;
  std::unique_ptr<ag::SparseDeconv3d> up_;
  std::unique_ptr<ScnUNetLevel> inner_;
};

class UNetSCN : public ag::Module {
 public:
  UNetSCN(const UNetSCNConfig& cfg, Rng& rng);

  // Per-point features [N, m] of the caller's per-point input features [N, in_channels] on its
  // voxelization (at least one voxel), with `maps` reset to vox.keys.
  ag::Var forward(const ag::Var& point_features, const sparse::Voxelization& vox, sparse::MapCache& maps);

  const UNetSCNConfig& config() const { return cfg_; }

 private:
  UNetSCNConfig cfg_;
  ag::SubmanifoldConv3d input_conv_;
  ScnUNetLevel unet_;
  ag::SparseBatchNormReLU output_bnrelu_;
};

// planes m, 2m, ..., levels * m.
std::vector<int64_t> unet_scn_planes(int64_t m, int levels);

}  // namespace comac::models
