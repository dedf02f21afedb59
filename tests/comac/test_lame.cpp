// LAME against dense references: the voxel-hash k-NN search against brute force, both
// affinities' products W Y against an explicitly formed dense W, the Laplacian optimisation
// against a dense double-precision re-statement of the official loop, and the method's
// output-only rule (parameters bit-identical, output different from the source softmax).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "comac/methods/lame/lame_method.h"
#include "comac/methods/source/source_method.h"
#include "tests/comac/method_fixtures.h"
#include "tests/support/test_support.h"
#include "tensor/threads.h"

using namespace comac;
using namespace comac::methods;

namespace {
Tensor cloud(Rng& rng, int64_t n, float extent, int64_t stride = 4) {
  Tensor p = Tensor::empty({n, stride});
  for (int64_t i = 0; i < p.numel(); ++i) p[i] = rng.uniform(-extent, extent);
  return p;
}

// Dense W of a k-NN graph (row i: ones at its neighbours), optionally symmetrised.
std::vector<double> dense_knn(const KnnGraph& g, bool symmetric) {
  const int64_t n = g.n;
  std::vector<double> w(static_cast<size_t>(n * n), 0.0);
  for (int64_t i = 0; i < n; ++i)
    for (int64_t j = 0; j < g.k; ++j) w[static_cast<size_t>(i * n + g.neighbours[i * g.k + j])] = 1.0;
  if (symmetric) {
    std::vector<double> s(w.size());
    for (int64_t i = 0; i < n; ++i)
      for (int64_t j = 0; j < n; ++j) s[i * n + j] = 0.5 * (w[i * n + j] + w[j * n + i]);
    return s;
  }
  return w;
}

std::vector<double> dense_linear(const Tensor& f) {
  const int64_t n = f.size(0), d = f.size(1);
  std::vector<double> w(static_cast<size_t>(n * n), 0.0);
  for (int64_t i = 0; i < n; ++i)
    for (int64_t j = 0; j < n; ++j) {
      double s = 0;
      for (int64_t c = 0; c < d; ++c) s += static_cast<double>(f[i * d + c]) * f[j * d + c];
      w[static_cast<size_t>(i * n + j)] = s;
    }
  return w;
}

std::vector<double> dense_apply(const std::vector<double>& w, const Tensor& y) {
  const int64_t n = y.size(0), K = y.size(1);
  std::vector<double> out(static_cast<size_t>(n * K), 0.0);
  for (int64_t i = 0; i < n; ++i)
    for (int64_t j = 0; j < n; ++j)
      for (int64_t c = 0; c < K; ++c) out[i * K + c] += w[i * n + j] * y[j * K + c];
  return out;
}

// The official laplacian_optimization with a dense kernel, in double.
std::vector<double> dense_lame(const std::vector<double>& w, const Tensor& probs, double lambda, int max_steps) {
  const int64_t n = probs.size(0), K = probs.size(1);
  std::vector<double> u(n * K), y(n * K), pw(n * K);
  auto softmax_rows = [&](std::vector<double>& out, const std::vector<double>& ex) {
    for (int64_t i = 0; i < n; ++i) {
      double m = -INFINITY, s = 0;
      for (int64_t c = 0; c < K; ++c) m = std::max(m, ex[i * K + c]);
      for (int64_t c = 0; c < K; ++c) s += std::exp(ex[i * K + c] - m);
      for (int64_t c = 0; c < K; ++c) out[i * K + c] = std::exp(ex[i * K + c] - m) / s;
    }
  };
  std::vector<double> ex(n * K);
  for (int64_t i = 0; i < n * K; ++i) {
    u[i] = -std::log(static_cast<double>(probs[i]) + 1e-10);
    ex[i] = -u[i];
  }
  softmax_rows(y, ex);
  double old_e = INFINITY;
  for (int it = 0; it < max_steps; ++it) {
    for (int64_t i = 0; i < n; ++i)
      for (int64_t c = 0; c < K; ++c) {
        double s = 0;
        for (int64_t j = 0; j < n; ++j) s += w[i * n + j] * y[j * K + c];
        pw[i * K + c] = lambda * s;
      }
    for (int64_t i = 0; i < n * K; ++i) ex[i] = -u[i] + pw[i];
    softmax_rows(y, ex);
    double e = 0;
    for (int64_t i = 0; i < n * K; ++i)
      e += u[i] * y[i] - lambda * pw[i] * y[i] + y[i] * std::log(std::max(y[i], 1e-20));
    if (it > 1 && std::fabs(e - old_e) <= 1e-8 * std::fabs(old_e)) break;
    old_e = e;
  }
  return y;
}

Tensor random_probs(Rng& rng, int64_t n, int64_t K, float scale) {
  Tensor p = Tensor::empty({n, K});
  for (int64_t i = 0; i < n; ++i) {
    double s = 0;
    for (int64_t c = 0; c < K; ++c) s += (p[i * K + c] = std::exp(rng.uniform(-scale, scale)));
    for (int64_t c = 0; c < K; ++c) p[i * K + c] = static_cast<float>(p[i * K + c] / s);
  }
  return p;
}

Tensor normalized_features(Rng& rng, int64_t n, int64_t d) {
  Tensor f = test::random_tensor({n, d}, rng);
  for (int64_t i = 0; i < n; ++i) {
    double s = 0;
    for (int64_t c = 0; c < d; ++c) s += f[i * d + c] * f[i * d + c];
    for (int64_t c = 0; c < d; ++c) f[i * d + c] = static_cast<float>(f[i * d + c] / std::sqrt(s));
  }
  return f;
}
}  // namespace

TEST(LameKnn, VoxelHashSearchEqualsBruteForce) {
  Rng rng(11);
  KnnSearch search;
  // Sizes around k + 1, cells from much smaller to much larger than the point spacing, and a
  // cloud with duplicated points and points on a grid (ties broken by index in both).
  for (int64_t n : {1, 2, 5, 6, 7, 40, 333}) {
    for (double cell : {0.2, 0.7, 50.0}) {
      Tensor p = cloud(rng, n, 3.0f);
      KnnGraph a, b;
      search.build(a, p, 5, cell);
      knn_graph_reference(b, p, 5);
      ASSERT_EQ(a.k, std::min<int64_t>(5, n - 1));
      EXPECT_TRUE(std::equal(a.neighbours.data(), a.neighbours.data() + a.neighbours.numel(), b.neighbours.data()))
          << "n " << n << " cell " << cell;
    }
  }
  Tensor grid = Tensor::empty({64, 3});
  for (int64_t i = 0; i < 64; ++i) {
    grid[i * 3] = static_cast<float>(i % 4);
    grid[i * 3 + 1] = static_cast<float>((i / 4) % 4);
    grid[i * 3 + 2] = static_cast<float>(i / 16 % 2);  // rows 32..63 duplicate rows 0..31
  }
  KnnGraph a, b;
  search.build(a, grid, 7, 1.0);
  knn_graph_reference(b, grid, 7);
  EXPECT_TRUE(std::equal(a.neighbours.data(), a.neighbours.data() + a.neighbours.numel(), b.neighbours.data()));
  Tensor bad = cloud(rng, 10, 1.0f);
  bad[5] = NAN;
  EXPECT_THROW(search.build(a, bad, 5, 0.5), Error);
}

TEST(LameAffinity, BothProductsEqualTheDenseMatrix) {
  Rng rng(12);
  const int64_t n = 57, K = 11, d = 8;
  Tensor y = random_probs(rng, n, K, 2.0f), out = Tensor::empty({n, K});
  // Linear: F (F^T Y) == (F F^T) Y.
  Tensor f = normalized_features(rng, n, d);
  LinearAffinity lin;
  lin.reset(f);
  lin.apply(out.data(), y.data(), K);
  std::vector<double> ref = dense_apply(dense_linear(f), y);
  for (int64_t i = 0; i < n * K; ++i) ASSERT_NEAR(out[i], ref[i], 1e-4 * (1 + std::fabs(ref[i]))) << i;
  // k-NN, plain and symmetric, through CHOLMOD.
  KnnSearch search;
  KnnGraph g;
  search.build(g, cloud(rng, n, 2.0f), 5, 0.5);
  KnnAffinity knn;
  for (bool sym : {false, true}) {
    knn.reset(g, sym);
    EXPECT_EQ(static_cast<int64_t>(knn.matrix().nzmax), n * 5);
    knn.apply(out.data(), y.data(), K);
    std::vector<double> r = dense_apply(dense_knn(g, sym), y);
    for (int64_t i = 0; i < n * K; ++i) ASSERT_NEAR(out[i], r[i], 1e-6) << "symmetric " << sym << " entry " << i;
  }
}

TEST(LameAffinity, LinearKernelMatchesTheDenseReferenceAroundChunkEdgesAtAnyThreadCount) {
  Rng rng(14);
  for (int64_t n : {1, 255, 256, 257, 513})
    for (int64_t d : {1, 8, 17})
      for (int64_t K : {1, 11}) {
        Tensor f = test::random_tensor({n, d}, rng), y = test::random_tensor({n, K}, rng);
        Tensor ref = Tensor::empty({n, K}), out1 = Tensor::empty({n, K}), out2 = Tensor::empty({n, K});
        BasicTensor<double> part = BasicTensor<double>::empty({linear_affinity_partials(n, d, K)});
        linear_affinity_reference(ref.data(), f.data(), y.data(), n, d, K);
        set_num_threads(1);
        linear_affinity_forward(out1.data(), part.data(), f.data(), y.data(), n, d, K);
        set_num_threads(2);
        linear_affinity_forward(out2.data(), part.data(), f.data(), y.data(), n, d, K);
        EXPECT_TRUE(test::bitwise_equal(out1, out2)) << n << " " << d << " " << K;
        EXPECT_LE(test::max_scaled_error(out2, ref, 1e-4, 1e-5), 1.0) << n << " " << d << " " << K;
      }
}

TEST(LameSolve, MatchesTheDenseOfficialLoop) {
  Rng rng(13);
  const int64_t n = 48, K = 5;
  Tensor probs = random_probs(rng, n, K, 3.0f), y;
  LameScratch scratch;
  LameOptions opt;
  // Linear affinity.
  Tensor f = normalized_features(rng, n, 6);
  LinearAffinity lin;
  lin.reset(f);
  int steps = lame_solve(y, probs, lin, opt, scratch);
  EXPECT_GE(steps, 1);
  std::vector<double> ref = dense_lame(dense_linear(f), probs, 1.0, 100);
  for (int64_t i = 0; i < n * K; ++i) ASSERT_NEAR(y[i], ref[i], 2e-4) << "linear " << i;
  // k-NN affinity; a larger lambda as well.
  KnnSearch search;
  KnnGraph g;
  search.build(g, cloud(rng, n, 2.0f), 5, 0.4);
  KnnAffinity knn;
  knn.reset(g, false);
  for (double lambda : {1.0, 0.3}) {
    opt.lambda = static_cast<float>(lambda);
    lame_solve(y, probs, knn, opt, scratch);
    std::vector<double> r = dense_lame(dense_knn(g, false), probs, lambda, 100);
    for (int64_t i = 0; i < n * K; ++i) ASSERT_NEAR(y[i], r[i], 2e-4) << "knn lambda " << lambda << " " << i;
    for (int64_t i = 0; i < n; ++i) {
      double s = 0;
      for (int64_t c = 0; c < K; ++c) s += y[i * K + c];
      ASSERT_NEAR(s, 1.0, 1e-5);
    }
  }
  // The same bits at one and two threads.
  Tensor y1, y2;
  set_num_threads(1);
  lame_solve(y1, probs, lin, opt, scratch);
  set_num_threads(2);
  lame_solve(y2, probs, lin, opt, scratch);
  EXPECT_TRUE(test::bitwise_equal(y1, y2));
}

TEST(LameMethod, ParametersStayBitIdenticalAndTheOutputDiffersFromTheSource) {
  models::SourceModel src = test::tiny_source(21);
  for (const char* affinity : {"linear", "knn"}) {
    LameSettings s = LameSettings::from_json(json::parse(std::string(R"({"affinity": ")") + affinity + "\"}"), "test");
    LameMethod lame(src, s);
    SourceMethod source(src, json::Value());
    std::vector<Tensor> before;
    for (auto* net : {static_cast<const ag::Module*>(lame.model().net2d.get()),
                      static_cast<const ag::Module*>(lame.model().net3d.get())})
      for (auto& np : net->named_parameters()) before.push_back(np.param->value().clone());
    Rng rng(22);
    for (int it = 0; it < 2; ++it) {
      data::Frame f = test::random_frame(rng, 200);
      FrameResult r = lame.step(f), q = source.step(f);
      ASSERT_EQ(r.prob3d.shape(), Shape({200, 11}));
      ASSERT_EQ(r.prob2d.shape(), Shape({200, 11}));
      EXPECT_GT(test::max_abs_diff(r.prob3d, q.prob3d), 1e-3) << affinity;
      EXPECT_GT(test::max_abs_diff(r.prob2d, q.prob2d), 1e-3) << affinity;
      EXPECT_FALSE(r.updated);
      for (int64_t i = 0; i < r.prob3d.numel(); ++i) ASSERT_TRUE(std::isfinite(r.prob3d[i]));
    }
    size_t j = 0;
    for (auto* net : {static_cast<const ag::Module*>(lame.model().net2d.get()),
                      static_cast<const ag::Module*>(lame.model().net3d.get())})
      for (auto& np : net->named_parameters()) EXPECT_TRUE(test::bitwise_equal(np.param->value(), before[j++]));
    // Guards: no points, no camera.
    FrameResult e = lame.step(test::random_frame(rng, 0));
    EXPECT_EQ(e.prob3d.size(0), 0);
    FrameResult nc = lame.step(test::random_frame(rng, 50, 24, 40, false));
    EXPECT_FALSE(nc.prob2d.defined());
    EXPECT_EQ(nc.prob3d.size(0), 50);
  }
  EXPECT_THROW(LameSettings::from_json(json::parse(R"({"affinity": "rbf"})"), "adapt.lame"), Error);
  EXPECT_THROW(LameSettings::from_json(json::parse(R"({"kk": 3})"), "adapt.lame"), Error);
}
