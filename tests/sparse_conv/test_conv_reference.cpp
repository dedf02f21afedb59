// The fast tiled path against the plain reference, over channel counts and tile sizes swept
// around the edges (1, odd, just under / at / over a tile), with the direct pair kernel
// (pair_fma: every width it takes, 8 to 64, forward and transposed) and with the GEMM, and the
// engine's edge cases.
#include <gtest/gtest.h>

#include "sparse_conv/conv.h"
#include "sparse_conv/map_cache.h"
#include "tensor/threads.h"
#include "tests/sparse_conv/sparse_test_util.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::sparse;
using test::C4;

namespace {

struct Result {
  Tensor y, dx, dw;
};

Result run_fast(const RuleView& v, const Tensor& x, const Tensor& w, const Tensor& r, int64_t tile,
                bool direct = true) {
  const ConvDims d{x.size(1), w.size(2), w.size(0)};
  Result res{Tensor::empty({v.n_out, d.cout}), Tensor::full({v.n_in, d.cin}, 0.5f),
             Tensor::full({d.volume, d.cin, d.cout}, -0.25f)};  // gradients accumulate onto these
  sparse_conv_forward(res.y.data(), x.data(), w.data(), v, d, {tile, direct});
  sparse_conv_backward_input(res.dx.data(), r.data(), w.data(), v, d, {tile, direct});
  sparse_conv_backward_weight(res.dw.data(), x.data(), r.data(), v, d);
  return res;
}

Result run_reference(const RuleView& v, const Tensor& x, const Tensor& w, const Tensor& r) {
  const ConvDims d{x.size(1), w.size(2), w.size(0)};
  Result res{Tensor::empty({v.n_out, d.cout}), Tensor::full({v.n_in, d.cin}, 0.5f),
             Tensor::full({d.volume, d.cin, d.cout}, -0.25f)};
  sparse_conv_forward_reference(res.y.data(), x.data(), w.data(), v, d);
  sparse_conv_backward_input_reference(res.dx.data(), r.data(), w.data(), v, d);
  sparse_conv_backward_weight_reference(res.dw.data(), x.data(), r.data(), v, d);
  return res;
}

void expect_close(const Result& a, const Result& b, const std::string& what) {
  EXPECT_LE(test::max_scaled_error(a.y, b.y, 1e-5, 1e-5), 1.0) << what << ": forward";
  EXPECT_LE(test::max_scaled_error(a.dx, b.dx, 1e-5, 1e-5), 1.0) << what << ": input gradient";
  EXPECT_LE(test::max_scaled_error(a.dw, b.dw, 1e-4, 1e-5), 1.0) << what << ": weight gradient";
}

bool bitwise(const Result& a, const Result& b) {
  return test::bitwise_equal(a.y, b.y) && test::bitwise_equal(a.dx, b.dx) && test::bitwise_equal(a.dw, b.dw);
}

// The three views of one random frame (level 0 submanifold, down 0 -> 1, up 1 -> 0).
struct Frame {
  MapCache maps;
  RuleView view[3];
  explicit Frame(const std::vector<C4>& sites) {
    maps.reset(test::keys_of(sites));
    view[0] = subm_view(maps.subm(0));
    view[1] = down_view(maps.down(0));
    view[2] = up_view(maps.down(0));
  }
};
constexpr int kVolume[3] = {27, 8, 8};

}  // namespace

TEST(ConvFastVsReference, ChannelAndTileSweep) {
  Rng rng(31);
  // 130 sites: the 64-row tile leaves a remainder; 1 and 7 are degenerate / odd tiles.
  auto sites = test::random_sites(rng, {0, 0, 0, 0}, {10, 10, 10}, 0.13);
  Frame f(sites);
  for (int kind = 0; kind < 3; ++kind)
    for (auto [cin, cout] : {std::pair<int64_t, int64_t>{1, 1}, {1, 16}, {3, 17}, {16, 16}, {17, 15}, {33, 64},
                             {8, 32}, {48, 8}, {24, 40}})
      for (int64_t tile : {1, 7, 63, 64, 65, 0})
        for (bool direct : {true, false}) {
          const RuleView& v = f.view[kind];
          Tensor x = test::random_tensor({v.n_in, cin}, rng), w = test::random_tensor({kVolume[kind], cin, cout}, rng),
                 r = test::random_tensor({v.n_out, cout}, rng);
          expect_close(run_fast(v, x, w, r, tile, direct), run_reference(v, x, w, r),
                       str("kind ", kind, " cin ", cin, " cout ", cout, " tile ", tile, " direct ", direct, " sites ",
                           v.n_in, "->", v.n_out));
        }
}

TEST(ConvEdgeCases, ZeroSitesGiveValidEmptyResults) {
  Frame f({});
  MapCache maps;
  maps.reset(KeyTensor::empty({0}));
  RuleView views[3] = {subm_view(maps.subm(0)), down_view(maps.down(0)), up_view(maps.down(0))};
  Rng rng(1);
  for (int kind = 0; kind < 3; ++kind) {
    Tensor x = Tensor::empty({0, 4}), w = test::random_tensor({kVolume[kind], 4, 6}, rng), r = Tensor::empty({0, 6});
    Result a = run_fast(views[kind], x, w, r, 0);
    EXPECT_EQ(a.y.shape(), (Shape{0, 6}));
    EXPECT_EQ(a.dx.shape(), (Shape{0, 4}));
    for (int64_t i = 0; i < a.dw.numel(); ++i) ASSERT_EQ(a.dw[i], -0.25f) << "no pairs: the weight gradient is unchanged";
  }
}

TEST(ConvEdgeCases, OnePointAndIsolatedPointsUseOnlyTheCentre) {
  Rng rng(2);
  std::vector<C4> iso;
  for (int i = 0; i < 40; ++i) iso.push_back({0, 2 * i, 5, -3 * i});
  std::sort(iso.begin(), iso.end());
  for (auto sites : {std::vector<C4>{{0, 7, -7, 7}}, iso}) {
    Frame f(sites);
    const RuleView& v = f.view[0];
    EXPECT_EQ(v.num_entries, 0);
    Tensor x = test::random_tensor({v.n_in, 5}, rng), w = test::random_tensor({27, 5, 3}, rng);
    Tensor y = Tensor::empty({v.n_out, 3});
    sparse_conv_forward(y.data(), x.data(), w.data(), v, {5, 3, 27});
    for (int64_t i = 0; i < v.n_out; ++i)
      for (int64_t b = 0; b < 3; ++b) {
        double e = 0;
        for (int64_t a = 0; a < 5; ++a) e += double(x[i * 5 + a]) * w[(13 * 5 + a) * 3 + b];
        EXPECT_NEAR(y[i * 3 + b], e, 1e-5);
      }
  }
}

TEST(ConvEdgeCases, OneAndTwoThreadsAgreeAndRunsRepeatBitForBit) {
  Rng rng(3);
  auto sites = test::random_sites(rng, {0, -20, -20, 0}, {40, 40, 8}, 0.15);
  Frame f(sites);
  for (int kind = 0; kind < 3; ++kind) {
    const RuleView& v = f.view[kind];
    Tensor x = test::random_tensor({v.n_in, 16}, rng), w = test::random_tensor({kVolume[kind], 16, 24}, rng),
           r = test::random_tensor({v.n_out, 24}, rng);
    set_num_threads(1);
    Result one = run_fast(v, x, w, r, 0);
    set_num_threads(2);
    Result two = run_fast(v, x, w, r, 0), again = run_fast(v, x, w, r, 0);
    EXPECT_TRUE(bitwise(two, again)) << "kind " << kind << ": a rerun at 2 threads";
    expect_close(one, two, str("kind ", kind, " 1 vs 2 threads"));
    EXPECT_TRUE(bitwise(one, two)) << "kind " << kind << ": fixed tiles make 1 and 2 threads identical";
  }
}

TEST(ConvEdgeCases, BadViewsAreClearErrors) {
  MapCache maps;
  maps.reset(test::keys_of({{0, 0, 0, 0}, {0, 0, 0, 1}}));
  RuleView v = subm_view(maps.subm(0));
  Tensor x = Tensor::zeros({2, 2}), w = Tensor::zeros({8, 2, 2}), y = Tensor::empty({2, 2});
  EXPECT_THROW(sparse_conv_forward(y.data(), x.data(), w.data(), v, {2, 2, 8}), Error) << "27-offset map, 8 weights";
}
