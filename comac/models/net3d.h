// The 3D branch and the one owner of the 3D frame state: it voxelises the points (in the
// camera's view), holds the hash table, the voxelization and the kernel maps across frames,
// runs the UNetSCN backbone on them, devoxelises the features back to the points, then a
// linear classifier (and xMUDA's optional second head). One empty-cloud rule: no points, or
// no point inside the voxel extent, never reach the backbone.
#pragma once
#include <memory>

#include "autograd/nn/linear.h"
#include "comac/models/net_output.h"
#include "comac/models/unet_scn.h"

namespace comac::models {

struct Net3DConfig {
  UNetSCNConfig scn;
  int64_t classes = 11;
  bool dual_head = false;
};

class Net3D : public ag::Module {
 public:
  Net3D(const Net3DConfig& cfg, Rng& rng);
  // points [N, >= 3] (x y z in metres). offset: an extra translation in voxels (pre-training's
  // random one), or null. N = 0 gives empty [0, F] / [0, C] outputs (every head). Points
  // outside the voxel extent are counted (last_out_of_extent()) and get the features of no
  // voxel (zero), by the voxelizer's documented policy; so does a cloud with no point inside.
  NetOutput forward(const Tensor& points, const float* offset = nullptr);
  // forward(points) on the voxelisation and kernel maps `donor` built in its last forward,
  // when that forward was of this same tensor (same storage, shape; the caller does not
  // change it in between) with no offset and the same voxel settings: they are swapped in
  // (the donor gets this net's old buffers for its next frame) instead of being built again.
  // A teacher and its student on one frame's cloud build them once. Otherwise: forward(points).
  NetOutput forward_on_frame_of(Net3D& donor, const Tensor& points);
  // Whether forward_on_frame_of(*this, points) would take this net's frame (a method with
  // several nets on one cloud picks its donor with it).
  bool holds_frame_of(const Tensor& points) const;
  const Net3DConfig& config() const { return cfg_; }
  int64_t feature_dim() const { return cfg_.scn.m; }
  int64_t last_out_of_extent() const { return vox_.out_of_extent; }
  int64_t last_voxels() const { return vox_.num_voxels; }
  UNetSCN& backbone() { return scn_; }
  const sparse::Voxelization& voxelization() const { return vox_; }  // this frame's
  sparse::MapCache& maps() { return maps_; }  // this frame's sites and kernel maps (built lazily)
  const sparse::MapCache& maps() const { return maps_; }

 private:
  Net3DConfig cfg_;
  UNetSCN scn_;
  ag::Linear head_;
  std::unique_ptr<ag::Linear> head2_;
  // Kept across frames so that a warm loop allocates nothing.
  sparse::CoordHashTable table_;
  sparse::Voxelization vox_;
  sparse::MapCache maps_;
  // What the frame above was built from (forward_on_frame_of): the points' storage and shape,
  // and whether an offset was given; null when there is no frame to share.
  const float* frame_points_ = nullptr;
  Shape frame_shape_;
  bool frame_offset_ = false;
  NetOutput backbone_and_heads(const Tensor& points);  // on vox_ / maps_ as they are
};

}  // namespace comac::models
