#include "comac/models/net3d.h"

namespace comac::models {

Net3D::Net3D(const Net3DConfig& cfg, Rng& rng)
    : cfg_(cfg),
      scn_(cfg.scn, rng),
      head_(cfg.scn.m, cfg.classes, rng) {
  register_module("net", &scn_);
  register_module("head", &head_);
  if (cfg.dual_head) {
    head2_ = std::make_unique<ag::Linear>(cfg.scn.m, cfg.classes, rng);
    register_module("head2", head2_.get());
  }
}

NetOutput Net3D::forward(const Tensor& points, const float* offset) {
  COMAC_CHECK(points.dim() == 2 && points.size(1) >= 3, "Net3D: points shape ", points.shape().str(),
              ", expected [N, >= 3]");
  frame_points_ = nullptr;
  if (points.size(0) == 0) {  // nothing in view: an empty prediction, no NaN
    vox_.num_points = 0;  // the counters describe this frame (the buffers stay for the next)
    vox_.out_of_extent = 0;
    vox_.num_voxels = 0;
    return backbone_and_heads(points);
  }
  sparse::VoxelizeOptions vo = cfg_.scn.voxelize;
  if (offset)
    for (int j = 0; j < 3; ++j) vo.offset[j] = offset[j];
  sparse::voxelize(vox_, table_, points.data(), points.size(0), points.size(1), vo);
  if (vox_.num_voxels > 0) {
    maps_.reset(vox_.keys, &table_);
    frame_points_ = points.data();
    frame_shape_ = points.shape();
    frame_offset_ = offset != nullptr;
  }
  return backbone_and_heads(points);
}

bool Net3D::holds_frame_of(const Tensor& points) const {
  return !frame_offset_ && frame_points_ && points.defined() && frame_points_ == points.data() &&
         frame_shape_ == points.shape();
}

NetOutput Net3D::forward_on_frame_of(Net3D& donor, const Tensor& points) {
  const sparse::VoxelizeOptions &a = cfg_.scn.voxelize, &b = donor.cfg_.scn.voxelize;
  const bool same_settings = a.scale == b.scale && a.full_scale == b.full_scale && a.shift_to_min == b.shift_to_min &&
                             a.batch == b.batch && a.out_of_extent == b.out_of_extent && a.offset[0] == b.offset[0] &&
                             a.offset[1] == b.offset[1] && a.offset[2] == b.offset[2];
  if (&donor == this || !same_settings || !donor.holds_frame_of(points)) return forward(points);
  std::swap(vox_, donor.vox_);
  maps_.swap_frame(donor.maps_);
  frame_points_ = donor.frame_points_;
  frame_shape_ = donor.frame_shape_;
  frame_offset_ = false;
  donor.frame_points_ = nullptr;  // its frame is this net's now
  return backbone_and_heads(points);
}

NetOutput Net3D::backbone_and_heads(const Tensor& points) {
  const int64_t n = points.size(0), F = cfg_.scn.m;
  NetOutput out;
  if (n == 0) {
    out.features = ag::Var(Tensor::empty({0, F}));
    out.logits = ag::Var(Tensor::empty({0, cfg_.classes}));
    if (head2_) out.logits2 = ag::Var(Tensor::empty({0, cfg_.classes}));
    return out;
  }
  if (vox_.num_voxels == 0) {
    // Every point beyond the extent: they keep zero features (the output layer's policy).
    out.features = ag::Var(Tensor::zeros({n, F}));
  } else {
    out.features = scn_.forward(ag::Var(Tensor::full({n, cfg_.scn.in_channels}, 1.0f)), vox_, maps_);
  }
  out.logits = head_.forward(out.features);
  if (head2_) out.logits2 = head2_->forward(out.features);
  return out;
}

}  // namespace comac::models
