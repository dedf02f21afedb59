// The three convolution kinds against dense 3D convolutions on small grids: submanifold =
// a dense 3x3x3 'same' convolution read at the active sites; down = a dense kernel-2 stride-2
// convolution read at the cells that have an active child; up = a dense transposed one read
// at the fine active sites. Inactive cells hold zeros. Gradients: the dense adjoints of
// <y, R>, written as loops over cells (no rulebook, no hash table).
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "sparse_conv/conv.h"
#include "sparse_conv/map_cache.h"
#include "tests/sparse_conv/sparse_test_util.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::sparse;
using test::C4;

namespace {

// A dense box of cells [lo, lo + ext) with C doubles per cell.
struct Dense {
  std::array<int32_t, 3> lo, ext;
  int64_t C;
  std::vector<double> v;
  Dense(std::array<int32_t, 3> l, std::array<int32_t, 3> e, int64_t c) : lo(l), ext(e), C(c) {
    v.assign(static_cast<size_t>(e[0] * e[1] * e[2] * c), 0.0);
  }
  int64_t cell(int32_t x, int32_t y, int32_t z) const {
    x -= lo[0], y -= lo[1], z -= lo[2];
    if (x < 0 || y < 0 || z < 0 || x >= ext[0] || y >= ext[1] || z >= ext[2]) return -1;
    return (int64_t{x} * ext[1] + y) * ext[2] + z;
  }
  double* at(int64_t c) { return v.data() + c * C; }
  template <class F>
  void for_cells(F f) const {
    for (int32_t x = 0; x < ext[0]; ++x)
      for (int32_t y = 0; y < ext[1]; ++y)
        for (int32_t z = 0; z < ext[2]; ++z) f(lo[0] + x, lo[1] + y, lo[2] + z);
  }
};

enum class Kind { Subm, Down, Up };

// Dense pairs (in cell, out cell, offset) of a kind, by cell arithmetic over the boxes.
void dense_pairs(Kind kind, const Dense& in, const Dense& out, const std::function<void(int64_t, int64_t, int)>& f) {
  out.for_cells([&](int32_t x, int32_t y, int32_t z) {
    const int64_t oc = out.cell(x, y, z);
    if (kind == Kind::Subm) {
      for (int k = 0; k < 27; ++k) {
        const int64_t ic = in.cell(x + subm_dx(k), y + subm_dy(k), z + subm_dz(k));
        if (ic >= 0) f(ic, oc, k);
      }
    } else if (kind == Kind::Down) {
      for (int o = 0; o < 8; ++o) {
        const int64_t ic = in.cell(2 * x + (o >> 2), 2 * y + ((o >> 1) & 1), 2 * z + (o & 1));
        if (ic >= 0) f(ic, oc, o);
      }
    } else {
      const int32_t px = test::floor_div2(x), py = test::floor_div2(y), pz = test::floor_div2(z);
      const int o = (x - 2 * px) * 4 + (y - 2 * py) * 2 + (z - 2 * pz);
      const int64_t ic = in.cell(px, py, pz);
      if (ic >= 0) f(ic, oc, o);
    }
  });
}

struct Case {
  std::vector<C4> in_sites, out_sites;
  RuleView view;
  int volume;
};

void run_case(Kind kind, double density, int64_t cin, int64_t cout, uint64_t seed) {
  Rng rng(seed);
  const std::array<int32_t, 3> flo{-3, 2, -5}, fext{7, 6, 9};  // odd origin and sizes: parents straddle cells
  auto fine = test::random_sites(rng, {0, flo[0], flo[1], flo[2]}, fext, density);
  MapCache maps;
  maps.reset(test::keys_of(fine));
  auto coarse = test::brute_parents(fine);
  const std::array<int32_t, 3> clo{test::floor_div2(flo[0]), test::floor_div2(flo[1]), test::floor_div2(flo[2])};
  const std::array<int32_t, 3> cext{test::floor_div2(flo[0] + fext[0] - 1) - clo[0] + 1,
                                    test::floor_div2(flo[1] + fext[1] - 1) - clo[1] + 1,
                                    test::floor_div2(flo[2] + fext[2] - 1) - clo[2] + 1};
  std::vector<C4> in_sites, out_sites;
  RuleView view;
  int volume;
  std::array<int32_t, 3> ilo, iext, olo, oext;
  if (kind == Kind::Subm) {
    in_sites = out_sites = fine;
    view = subm_view(maps.subm(0));
    volume = 27;
    ilo = olo = flo, iext = oext = fext;
  } else if (kind == Kind::Down) {
    in_sites = fine, out_sites = coarse;
    view = down_view(maps.down(0));
    volume = 8;
    ilo = flo, iext = fext, olo = clo, oext = cext;
  } else {
    in_sites = coarse, out_sites = fine;
    view = up_view(maps.down(0));
    volume = 8;
    ilo = clo, iext = cext, olo = flo, oext = fext;
  }
  if (kind == Kind::Down) {  // the engine's parents are the cells with an active child
    ASSERT_EQ(maps.num_sites(1), static_cast<int64_t>(coarse.size()));
    for (size_t i = 0; i < coarse.size(); ++i)
      EXPECT_EQ(unpack_key(maps.keys(1)[static_cast<int64_t>(i)]),
                (Coord{coarse[i][0], coarse[i][1], coarse[i][2], coarse[i][3]}));
  }
  const int64_t ni = static_cast<int64_t>(in_sites.size()), no = static_cast<int64_t>(out_sites.size());
  Tensor x = test::random_tensor({ni, cin}, rng), w = test::random_tensor({volume, cin, cout}, rng),
         r = test::random_tensor({no, cout}, rng);

  // Dense oracle.
  Dense X(ilo, iext, cin), Y(olo, oext, cout), R(olo, oext, cout), DX(ilo, iext, cin);
  std::vector<double> DW(static_cast<size_t>(volume * cin * cout), 0.0);
  for (int64_t i = 0; i < ni; ++i)
    for (int64_t c = 0; c < cin; ++c) X.at(X.cell(in_sites[i][1], in_sites[i][2], in_sites[i][3]))[c] = x[i * cin + c];
  for (int64_t o = 0; o < no; ++o)
    for (int64_t c = 0; c < cout; ++c)
      R.at(R.cell(out_sites[o][1], out_sites[o][2], out_sites[o][3]))[c] = r[o * cout + c];
  dense_pairs(kind, X, Y, [&](int64_t ic, int64_t oc, int k) {
    for (int64_t a = 0; a < cin; ++a)
      for (int64_t b = 0; b < cout; ++b) {
        const double wk = w[(k * cin + a) * cout + b];
        Y.at(oc)[b] += X.at(ic)[a] * wk;
        DX.at(ic)[a] += R.at(oc)[b] * wk;
        DW[static_cast<size_t>((k * cin + a) * cout + b)] += X.at(ic)[a] * R.at(oc)[b];
      }
  });

  // The engine's fast path.
  const ConvDims d{cin, cout, volume};
  Tensor y = Tensor::empty({no, cout}), dx = Tensor::zeros({ni, cin}), dw = Tensor::zeros({volume, cin, cout});
  sparse_conv_forward(y.data(), x.data(), w.data(), view, d);
  sparse_conv_backward_input(dx.data(), r.data(), w.data(), view, d);
  sparse_conv_backward_weight(dw.data(), x.data(), r.data(), view, d);

  Tensor ey = Tensor::empty({no, cout}), edx = Tensor::empty({ni, cin}), edw = Tensor::empty({volume, cin, cout});
  for (int64_t o = 0; o < no; ++o)
    for (int64_t c = 0; c < cout; ++c)
      ey[o * cout + c] = static_cast<float>(Y.at(Y.cell(out_sites[o][1], out_sites[o][2], out_sites[o][3]))[c]);
  for (int64_t i = 0; i < ni; ++i)
    for (int64_t c = 0; c < cin; ++c)
      edx[i * cin + c] = static_cast<float>(DX.at(DX.cell(in_sites[i][1], in_sites[i][2], in_sites[i][3]))[c]);
  for (size_t i = 0; i < DW.size(); ++i) edw[static_cast<int64_t>(i)] = static_cast<float>(DW[i]);
  const char* names[] = {"subm", "down", "up"};
  SCOPED_TRACE(str(names[static_cast<int>(kind)], " density ", density, " cin ", cin, " cout ", cout, " sites ", ni,
                   " -> ", no));
  EXPECT_LE(test::max_scaled_error(y, ey, 1e-5, 1e-5), 1.0) << "forward";
  EXPECT_LE(test::max_scaled_error(dx, edx, 1e-5, 1e-5), 1.0) << "input gradient";
  EXPECT_LE(test::max_scaled_error(dw, edw, 1e-4, 1e-5), 1.0) << "weight gradient";
}

}  // namespace

class DenseOracle : public ::testing::TestWithParam<std::tuple<Kind, double>> {};

TEST_P(DenseOracle, ForwardAndBothGradients) {
  auto [kind, density] = GetParam();
  uint64_t seed = 100;
  for (auto [cin, cout] : {std::pair<int64_t, int64_t>{1, 1}, {3, 5}, {16, 16}, {7, 20}}) run_case(kind, density, cin, cout, seed++);
}

INSTANTIATE_TEST_SUITE_P(AllKindsAndDensities, DenseOracle,
                         ::testing::Combine(::testing::Values(Kind::Subm, Kind::Down, Kind::Up),
                                            ::testing::Values(0.01, 0.1, 0.5, 1.0)));
