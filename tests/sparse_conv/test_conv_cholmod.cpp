// An independent oracle from SuiteSparse: each offset's rule, found by brute-force neighbour
// search, is a sparse selection matrix S_k [n_out, n_in] (S_k(o, i) = 1 when out site o reads
// in site i through offset k), and
//   y = sum_k S_k X W_k,   dX = sum_k S_k^T R W_k^T,   dW_k = X^T S_k^T R,
// with the sparse products done by cholmod_sdmult and the small dense ones in double here.
#include <gtest/gtest.h>

#include <cholmod.h>

#include "sparse_conv/conv.h"
#include "sparse_conv/map_cache.h"
#include "tests/sparse_conv/sparse_test_util.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::sparse;
using test::C4;

namespace {

struct Cholmod {
  cholmod_common c;
  Cholmod() { cholmod_start(&c); }
  ~Cholmod() { cholmod_finish(&c); }
};

// Dense column-major [rows, cols] from / to our row-major buffers.
cholmod_dense* dense_from(const std::vector<double>& rowmajor, int64_t rows, int64_t cols, cholmod_common* c) {
  cholmod_dense* d = cholmod_allocate_dense(rows, cols, rows, CHOLMOD_REAL, c);
  double* x = static_cast<double*>(d->x);
  for (int64_t i = 0; i < rows; ++i)
    for (int64_t j = 0; j < cols; ++j) x[i + j * rows] = rowmajor[static_cast<size_t>(i * cols + j)];
  return d;
}

// out += (transpose ? S^T : S) * Z for S given by (out, in) pairs.
void sdmult(std::vector<double>& out, const std::vector<std::pair<int64_t, int64_t>>& pairs, int64_t n_out,
            int64_t n_in, const std::vector<double>& z, int64_t cols, bool transpose, cholmod_common* c) {
  cholmod_triplet* t = cholmod_allocate_triplet(n_out, n_in, std::max<size_t>(pairs.size(), 1), 0, CHOLMOD_REAL, c);
  auto* ti = static_cast<int*>(t->i);
  auto* tj = static_cast<int*>(t->j);
  auto* tx = static_cast<double*>(t->x);
  for (size_t p = 0; p < pairs.size(); ++p) {
    ti[p] = static_cast<int>(pairs[p].first);
    tj[p] = static_cast<int>(pairs[p].second);
    tx[p] = 1.0;
  }
  t->nnz = pairs.size();
  cholmod_sparse* S = cholmod_triplet_to_sparse(t, 0, c);
  const int64_t zr = transpose ? n_out : n_in, yr = transpose ? n_in : n_out;
  cholmod_dense* Z = dense_from(z, zr, cols, c);
  cholmod_dense* Y = cholmod_zeros(yr, cols, CHOLMOD_REAL, c);
  double one[2] = {1, 0}, zero[2] = {0, 0};
  ASSERT_TRUE(cholmod_sdmult(S, transpose ? 1 : 0, one, zero, Z, Y, c));
  const double* y = static_cast<const double*>(Y->x);
  for (int64_t i = 0; i < yr; ++i)
    for (int64_t j = 0; j < cols; ++j) out[static_cast<size_t>(i * cols + j)] += y[i + j * yr];
  cholmod_free_dense(&Y, c);
  cholmod_free_dense(&Z, c);
  cholmod_free_sparse(&S, c);
  cholmod_free_triplet(&t, c);
}

enum class Kind { Subm, Down, Up };

void run(Kind kind, int64_t cin, int64_t cout, uint64_t seed) {
  Rng rng(seed);
  auto fine = test::random_sites(rng, {0, -9, 0, -4}, {24, 20, 18}, 0.12, 2);
  auto coarse = test::brute_parents(fine);
  MapCache maps;
  maps.reset(test::keys_of(fine));
  // Brute-force rules: (in, out, offset) triplets.
  std::set<std::array<int64_t, 3>> rules;
  int volume = 8;
  std::vector<C4>*in_sites = &fine, *out_sites = &fine;
  RuleView view;
  if (kind == Kind::Subm) {
    rules = test::brute_subm(fine);
    volume = 27;
    view = subm_view(maps.subm(0));
  } else {
    auto down = test::brute_down(fine, coarse);  // (child, parent, o)
    if (kind == Kind::Down) {
      rules = down;
      out_sites = &coarse;
      view = down_view(maps.down(0));
    } else {
      for (auto& t : down) rules.insert({t[1], t[0], t[2]});
      in_sites = &coarse;
      view = up_view(maps.down(0));
    }
  }
  const int64_t ni = static_cast<int64_t>(in_sites->size()), no = static_cast<int64_t>(out_sites->size());
  Tensor x = test::random_tensor({ni, cin}, rng), w = test::random_tensor({volume, cin, cout}, rng),
         r = test::random_tensor({no, cout}, rng);

  Cholmod cm;
  std::vector<double> y(static_cast<size_t>(no * cout), 0.0), dx(static_cast<size_t>(ni * cin), 0.0),
      dw(static_cast<size_t>(volume * cin * cout), 0.0);
  for (int k = 0; k < volume; ++k) {
    std::vector<std::pair<int64_t, int64_t>> pairs;  // (out, in)
    for (auto& t : rules)
      if (t[2] == k) pairs.push_back({t[1], t[0]});
    // Z = X W_k [ni, cout]; y += S_k Z.
    std::vector<double> z(static_cast<size_t>(ni * cout), 0.0);
    for (int64_t i = 0; i < ni; ++i)
      for (int64_t a = 0; a < cin; ++a)
        for (int64_t b = 0; b < cout; ++b) z[static_cast<size_t>(i * cout + b)] += double(x[i * cin + a]) * w[(k * cin + a) * cout + b];
    sdmult(y, pairs, no, ni, z, cout, false, &cm.c);
    // T = S_k^T R [ni, cout]; dX += T W_k^T; dW_k = X^T T.
    std::vector<double> rr(static_cast<size_t>(no * cout)), t(static_cast<size_t>(ni * cout), 0.0);
    for (int64_t i = 0; i < no * cout; ++i) rr[static_cast<size_t>(i)] = r[i];
    sdmult(t, pairs, no, ni, rr, cout, true, &cm.c);
    for (int64_t i = 0; i < ni; ++i)
      for (int64_t a = 0; a < cin; ++a)
        for (int64_t b = 0; b < cout; ++b) {
          const double tv = t[static_cast<size_t>(i * cout + b)];
          dx[static_cast<size_t>(i * cin + a)] += tv * w[(k * cin + a) * cout + b];
          dw[static_cast<size_t>((k * cin + a) * cout + b)] += double(x[i * cin + a]) * tv;
        }
  }

  const ConvDims d{cin, cout, volume};
  Tensor fy = Tensor::empty({no, cout}), fdx = Tensor::zeros({ni, cin}), fdw = Tensor::zeros({volume, cin, cout});
  sparse_conv_forward(fy.data(), x.data(), w.data(), view, d);
  sparse_conv_backward_input(fdx.data(), r.data(), w.data(), view, d);
  sparse_conv_backward_weight(fdw.data(), x.data(), r.data(), view, d);
  auto to_tensor = [](const std::vector<double>& v, Shape s) {
    Tensor t = Tensor::empty(s);
    for (int64_t i = 0; i < t.numel(); ++i) t[i] = static_cast<float>(v[static_cast<size_t>(i)]);
    return t;
  };
  SCOPED_TRACE(str("kind ", static_cast<int>(kind), " cin ", cin, " cout ", cout, " sites ", ni, " -> ", no,
                   " pairs ", rules.size()));
  EXPECT_EQ(view.pairs(), static_cast<int64_t>(rules.size()));
  EXPECT_LE(test::max_scaled_error(fy, to_tensor(y, {no, cout}), 1e-5, 1e-5), 1.0);
  EXPECT_LE(test::max_scaled_error(fdx, to_tensor(dx, {ni, cin}), 1e-5, 1e-5), 1.0);
  EXPECT_LE(test::max_scaled_error(fdw, to_tensor(dw, {volume, cin, cout}), 1e-4, 1e-5), 1.0);
}

}  // namespace

TEST(CholmodOracle, Submanifold) {
  run(Kind::Subm, 16, 16, 1);
  run(Kind::Subm, 5, 9, 2);
}
TEST(CholmodOracle, DownSampling) {
  run(Kind::Down, 16, 32, 3);
  run(Kind::Down, 3, 2, 4);
}
TEST(CholmodOracle, UpSampling) {
  run(Kind::Up, 32, 16, 5);
  run(Kind::Up, 2, 7, 6);
}
