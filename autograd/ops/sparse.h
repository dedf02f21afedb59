// Sparse 3D tensors and their differentiable ops (SparseConvNet's layers), over sparse_conv/.
//
// A SparseTensor is a feature matrix [sites, C] on the sites of one level of a MapCache. The
// cache (not owned, it outlives the frame's ops) holds the sites of every level and builds
// each kernel map once; ops keep the maps they used for their backward.
#pragma once
#include "autograd/var.h"
#include "sparse_conv/map_cache.h"
#include "sparse_conv/voxelize.h"

namespace comac::ag {

struct SparseTensor {
  Var features;                      // [sites of `level`, C]
  int level = 0;
  sparse::MapCache* maps = nullptr;  // not owned
  int64_t num_sites() const { return features.size(0); }
  int64_t channels() const { return features.size(1); }
  SparseTensor with_features(Var f) const { return {std::move(f), level, maps}; }
};

// Input layer (mode 4): point features [N, C] averaged into the voxels of `vox`, which must be
// the level-0 sites of `maps` (MapCache::reset(vox.keys)).
SparseTensor sparse_input(const Var& point_features, const sparse::Voxelization& vox, sparse::MapCache& maps);
// Output layer: each point of `vox` gets its voxel's features -> [N, C] (zero rows for
// dropped points). x must be on level 0.
Var sparse_output(const SparseTensor& x, const sparse::Voxelization& vox);

// Submanifold 3x3x3 convolution, weight [27, Cin, Cout], no bias: same sites out.
SparseTensor subm_conv3d(const SparseTensor& x, const Var& weight);
// Kernel 2, stride 2 convolution, weight [8, Cin, Cout]: level -> level + 1.
SparseTensor sparse_conv3d(const SparseTensor& x, const Var& weight);
// Its transpose, weight [8, Cin, Cout]: level -> level - 1, onto the sites that were down-sampled.
SparseTensor sparse_deconv3d(const SparseTensor& x, const Var& weight);
// Features of a and b side by side, [sites, Ca + Cb] (SparseConvNet's JoinTable); same sites.
SparseTensor join_features(const SparseTensor& a, const SparseTensor& b);

}  // namespace comac::ag
