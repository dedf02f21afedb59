#include "autograd/ops/sparse.h"

#include <cstring>

#include "autograd/tape.h"
#include "sparse_conv/conv.h"
#include "tensor/threads.h"

namespace comac::ag {

namespace sp = comac::sparse;

namespace {
void check_sparse(const SparseTensor& x, const char* op) {
  COMAC_CHECK(x.maps != nullptr && x.features.defined(), op, ": sparse tensor without sites or features");
  COMAC_CHECK(x.features.dim() == 2, op, ": features of shape ", x.features.shape().str(), ", expected [sites, C]");
  COMAC_CHECK(x.features.size(0) == x.maps->num_sites(x.level), op, ": ", x.features.size(0),
              " feature rows for the ", x.maps->num_sites(x.level), " sites of level ", x.level);
}

void check_weight(const Var& w, int64_t volume, int64_t cin, const char* op) {
  COMAC_CHECK(w.defined() && w.dim() == 3 && w.size(0) == volume && w.size(1) == cin, op, ": weight of shape ",
              w.defined() ? w.shape().str() : std::string("(undefined)"), ", expected [", volume, ", ", cin,
              ", Cout]");
}

// The op of every convolution kind: y = conv(x) over `view`, whose maps `keep` holds alive.
template <class Keep>
Var conv_op(const char* name, const Var& x, const Var& w, int64_t n_out, Keep keep,
            sp::RuleView (*make_view)(const Keep&)) {
  const sp::ConvDims d{.cin = w.size(1), .cout = w.size(2), .volume = w.size(0)};
  Tensor y = Tensor::empty({n_out, d.cout});
  sp::sparse_conv_forward(y.data(), x.value().data(), w.value().data(), make_view(keep), d);
  return make_result(name, std::move(y), needs_grad({&x, &w}), [x, w, keep, d, make_view](Node* out) {
    const sp::RuleView v = make_view(keep);
    if (x.requires_grad())
      sp::sparse_conv_backward_input(x.grad_buffer().data(), out->grad.data(), w.value().data(), v, d);
    if (w.requires_grad())
      sp::sparse_conv_backward_weight(w.grad_buffer().data(), x.value().data(), out->grad.data(), v, d);
  });
}
}  // namespace

SparseTensor sparse_input(const Var& point_features, const sp::Voxelization& vox, sp::MapCache& maps) {
  COMAC_CHECK(point_features.defined() && point_features.dim() == 2 && point_features.size(0) == vox.num_points,
              "sparse_input: point features of shape ",
              point_features.defined() ? point_features.shape().str() : std::string("(undefined)"), " for ",
              vox.num_points, " points");
  COMAC_CHECK(maps.has_frame() && maps.num_sites(0) == vox.num_voxels, "sparse_input: the map cache holds ",
              maps.has_frame() ? maps.num_sites(0) : 0, " level-0 sites for ", vox.num_voxels,
              " voxels (reset it with the voxelization's keys)");
  const sp::KeyTensor& k0 = maps.keys(0);
  COMAC_CHECK(k0.shares_storage(vox.keys) ||
                  std::memcmp(k0.data(), vox.keys.data(), sizeof(uint64_t) * static_cast<size_t>(k0.numel())) == 0,
              "sparse_input: the map cache's level-0 sites are not the voxelization's voxels");
  const int64_t C = point_features.size(1);
  Tensor y = Tensor::empty({vox.num_voxels, C});
  sp::voxel_mean_forward(y.data(), point_features.value().data(), vox, C);
  Var f = make_result("sparse_input", std::move(y), needs_grad({&point_features}),
                      [x = point_features, vox, C](Node* out) {
                        sp::voxel_mean_backward(x.grad_buffer().data(), out->grad.data(), vox, C);
                      });
  return {f, 0, &maps};
}

Var sparse_output(const SparseTensor& x, const sp::Voxelization& vox) {
  check_sparse(x, "sparse_output");
  COMAC_CHECK(x.level == 0 && x.num_sites() == vox.num_voxels, "sparse_output: level ", x.level, " with ",
              x.num_sites(), " sites, expected level 0 with the ", vox.num_voxels, " voxels");
  const int64_t C = x.channels();
  Tensor y = Tensor::empty({vox.num_points, C});
  sp::devoxelize_forward(y.data(), x.features.value().data(), vox, C);
  return make_result("sparse_output", std::move(y), needs_grad({&x.features}), [f = x.features, vox, C](Node* out) {
    sp::devoxelize_backward(f.grad_buffer().data(), out->grad.data(), vox, C);
  });
}

SparseTensor subm_conv3d(const SparseTensor& x, const Var& weight) {
  check_sparse(x, "subm_conv3d");
  check_weight(weight, sp::kSubmVolume, x.channels(), "subm_conv3d");
  const sp::SubmMap& m = x.maps->subm(x.level);
  Var y = conv_op<sp::SubmMap>("subm_conv3d", x.features, weight, m.num_sites, m, &sp::subm_view);
  return x.with_features(std::move(y));
}

SparseTensor sparse_conv3d(const SparseTensor& x, const Var& weight) {
  check_sparse(x, "sparse_conv3d");
  check_weight(weight, sp::kDownVolume, x.channels(), "sparse_conv3d");
  const sp::DownMap& m = x.maps->down(x.level);
  Var y = conv_op<sp::DownMap>("sparse_conv3d", x.features, weight, m.num_out, m, &sp::down_view);
  return {std::move(y), x.level + 1, x.maps};
}

SparseTensor sparse_deconv3d(const SparseTensor& x, const Var& weight) {
  check_sparse(x, "sparse_deconv3d");
  COMAC_CHECK(x.level >= 1, "sparse_deconv3d: level 0 has no finer level to up-sample to");
  check_weight(weight, sp::kDownVolume, x.channels(), "sparse_deconv3d");
  const sp::DownMap& m = x.maps->down(x.level - 1);
  Var y = conv_op<sp::DownMap>("sparse_deconv3d", x.features, weight, m.num_in, m, &sp::up_view);
  return {std::move(y), x.level - 1, x.maps};
}

SparseTensor join_features(const SparseTensor& a, const SparseTensor& b) {
  check_sparse(a, "join_features");
  check_sparse(b, "join_features");
  COMAC_CHECK(a.maps == b.maps && a.level == b.level, "join_features: the two tensors are on different sites");
  const int64_t N = a.num_sites(), ca = a.channels(), cb = b.channels(), C = ca + cb;
  Tensor y = Tensor::empty({N, C});
  const float* pa = a.features.value().data();
  const float* pb = b.features.value().data();
  float* py = y.data();
#pragma omp parallel for num_threads(comac::num_threads()) schedule(static) if (N * C > (1 << 16))
  for (int64_t i = 0; i < N; ++i) {
    for (int64_t c = 0; c < ca; ++c) py[i * C + c] = pa[i * ca + c];
    for (int64_t c = 0; c < cb; ++c) py[i * C + ca + c] = pb[i * cb + c];
  }
  Var f = make_result("join_features", std::move(y), needs_grad({&a.features, &b.features}),
                      [fa = a.features, fb = b.features, N, ca, cb, C](Node* out) {
                        const float* g = out->grad.data();
                        float* ga = fa.requires_grad() ? fa.grad_buffer().data() : nullptr;
                        float* gb = fb.requires_grad() ? fb.grad_buffer().data() : nullptr;
#pragma omp parallel for num_threads(comac::num_threads()) schedule(static) if (N * C > (1 << 16))
                        for (int64_t i = 0; i < N; ++i) {
                          if (ga)
                            for (int64_t c = 0; c < ca; ++c) ga[i * ca + c] += g[i * C + c];
                          if (gb)
                            for (int64_t c = 0; c < cb; ++c) gb[i * cb + c] += g[i * C + ca + c];
                        }
                      });
  return a.with_features(std::move(f));
}

}  // namespace comac::ag
