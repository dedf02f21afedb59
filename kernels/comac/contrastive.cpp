#include "kernels/comac/contrastive.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "kernels/fast_exp.h"
#include "kernels/gemm.h"
#include "tensor/arena.h"
#include "tensor/error.h"
#include "tensor/threads.h"

namespace comac::kernels {

namespace {
constexpr int64_t kBlock = 64;   // anchors per block
constexpr int64_t kTile = 512;   // queue entries per tile: [64, 512] similarities stay in L2

void check_inputs(const int32_t* cls, int64_t m, int64_t k, int64_t nq, const ContrastiveArgs& args) {
  COMAC_CHECK(k >= 2, "class_contrastive: ", k, " classes; negatives need at least 2");
  COMAC_CHECK(nq >= 1, "class_contrastive: empty queues");
  COMAC_CHECK(args.temperature > 0.0f, "class_contrastive: temperature ", args.temperature, " must be positive");
  for (int64_t i = 0; i < m; ++i)
    COMAC_CHECK(cls[i] >= 0 && cls[i] < k, "class_contrastive: anchor ", i, " has class ", cls[i], " outside [0, ",
                k, ")");
}

double row_norm(const float* x, int64_t f) {
  double s = 0.0;
  for (int64_t j = 0; j < f; ++j) s += static_cast<double>(x[j]) * x[j];
  return std::sqrt(s);
}
}  // namespace

// One pass over the queues per block of anchors, tile by tile (each tile inside one class):
//   S = A_blk Q_t^T / T            (GEMM, in cache)
//   E = exp(S - shift_i)           E_c[i] += row sums        (per-class sums of the softmax)
//   W_c += E Q_t                   (GEMM: per-class exp-weighted sums of queue rows)
// With shift_i >= max_j s_ij (the Cauchy-Schwarz bound |a_i| max|q| / T, or the exact row
// maximum from an extra pass when that bound is loose enough to underflow), every exp is
// in (0, 1]. Then L_i and dL/da_i = (1/T) sum_c mult_c W_c (+ the positive mean for the log
// form) follow from the per-class sums alone: the [M, K Nq] similarity matrix never exists.
double class_contrastive_forward_backward(float* da, float dloss, const float* a, const int32_t* cls,
                                          const float* q, int64_t m, int64_t f, int64_t k, int64_t nq,
                                          const ContrastiveArgs& args) {
  check_inputs(cls, m, k, nq, args);
  if (m == 0) return 0.0;
  const bool grad = da != nullptr;
  const int64_t blocks = (m + kBlock - 1) / kBlock;
  const float inv_t = 1.0f / args.temperature;
  const double inv_nq = 1.0 / static_cast<double>(nq);
  const double scale = args.mean_reduction ? 1.0 / static_cast<double>(m) : 1.0;
  // Queue statistics: the largest row norm (for the shift) and per-class row sums (for the
  // positive mean), in double, in a fixed order.
  Arena& arena = thread_arena();
  Arena::Scope outer(arena);
  double qmax = 0.0;
  double* qsum = arena.alloc<double>(static_cast<size_t>(k * f));
  for (int64_t i = 0; i < k * f; ++i) qsum[i] = 0.0;
  for (int64_t c = 0; c < k; ++c) {
    double* qs = qsum + c * f;
    for (int64_t j = c * nq; j < (c + 1) * nq; ++j) {
      const float* row = q + j * f;
      float n2 = 0.0f;
      for (int64_t t = 0; t < f; ++t) {
        n2 += row[t] * row[t];
        qs[t] += row[t];
      }
      qmax = std::max(qmax, static_cast<double>(n2));
    }
  }
  qmax = std::sqrt(qmax) * (1.0 + 1e-6);  // a bound: float rounding of the norms is covered
  double* block_loss = arena.alloc<double>(static_cast<size_t>(blocks));
#pragma omp parallel for num_threads(comac::threads_for(m * k * nq * f, 1 << 18)) schedule(static)
  for (int64_t b = 0; b < blocks; ++b) {
    Arena& arena = thread_arena();
    Arena::Scope scope(arena);
    const int64_t i0 = b * kBlock, rows = std::min(kBlock, m - i0);
    const float* ab = a + i0 * f;
    float* s = arena.alloc<float>(static_cast<size_t>(rows * kTile));
    float* shift = arena.alloc<float>(static_cast<size_t>(rows));
    double* esum = arena.alloc<double>(static_cast<size_t>(rows * k));       // [rows, K]
    float* w = grad ? arena.alloc<float>(static_cast<size_t>(k * rows * f)) : nullptr;  // [K, rows, F]
    bool exact = false;
    for (int64_t r = 0; r < rows; ++r) {
      shift[r] = static_cast<float>(row_norm(ab + r * f, f) * qmax * inv_t);
      exact |= shift[r] > 40.0f;  // e^(s - shift) could underflow: use the exact maximum
    }
    auto for_each_tile = [&](auto&& body) {
      for (int64_t c = 0; c < k; ++c)
        for (int64_t t0 = 0; t0 < nq; t0 += kTile) {
          const int64_t cols = std::min(kTile, nq - t0);
          const float* qt = q + (c * nq + t0) * f;
          gemm(s, ab, qt, {.M = rows, .N = cols, .K = f, .trans_b = true, .alpha = inv_t});
          body(c, cols, qt);
        }
    };
    if (exact) {
      for (int64_t r = 0; r < rows; ++r) shift[r] = -INFINITY;
      for_each_tile([&](int64_t, int64_t cols, const float*) {
        for (int64_t r = 0; r < rows; ++r)
          for (int64_t j = 0; j < cols; ++j) shift[r] = std::max(shift[r], s[r * cols + j]);
      });
    }
    for (int64_t i = 0; i < rows * k; ++i) esum[i] = 0.0;
    if (grad)
      for (int64_t i = 0; i < k * rows * f; ++i) w[i] = 0.0f;
    for_each_tile([&](int64_t c, int64_t cols, const float* qt) {
      for (int64_t r = 0; r < rows; ++r) {
        esum[r * k + c] += exp_shift_sum(s + r * cols, cols, shift[r]);
      }
      if (grad) gemm(w + c * rows * f, s, qt, {.M = rows, .N = f, .K = cols, .beta = 1.0f});
    });
    double acc = 0.0;
    for (int64_t r = 0; r < rows; ++r) {
      const int64_t c = cls[i0 + r];
      const float* ar = ab + r * f;
      double pos = esum[r * k + c], all = 0.0;
      for (int64_t cc = 0; cc < k; ++cc) all += esum[r * k + cc];
      const double den = args.denominator_all ? all : all - pos;
      if (args.log_ratio) {
        // -(1/Nq) sum_p (s_p - log sum_D e^s) = -<a, mean_p q>/T + shift + log(den)
        double dot = 0.0;
        for (int64_t t = 0; t < f; ++t) dot += ar[t] * qsum[c * f + t];
        acc += -dot * inv_nq * inv_t + shift[r] + std::log(den);
      } else {
        acc += -inv_nq * pos / den;
      }
      if (!grad) continue;
      const double g = dloss * scale * inv_t;
      float* dr = da + (i0 + r) * f;
      for (int64_t cc = 0; cc < k; ++cc) {
        const bool in_p = cc == c, in_d = args.denominator_all || cc != c;
        double mult = 0.0;
        if (args.log_ratio) {
          if (in_d) mult = 1.0 / den;
        } else {
          if (in_p) mult -= inv_nq / den;
          if (in_d) mult += inv_nq * pos / (den * den);
        }
        if (mult == 0.0) continue;
        const float* wr = w + (cc * rows + r) * f;
        const float fm = static_cast<float>(g * mult);
        for (int64_t t = 0; t < f; ++t) dr[t] += fm * wr[t];
      }
      if (args.log_ratio)  // the positive term: -(1/Nq) sum_p q_p
        for (int64_t t = 0; t < f; ++t) dr[t] += static_cast<float>(-g * inv_nq * qsum[c * f + t]);
    }
    block_loss[b] = acc;
  }
  double loss = 0.0;
  for (int64_t b = 0; b < blocks; ++b) loss += block_loss[b];
  return loss * scale;
}

double class_contrastive_reference(float* da, float dloss, const float* a, const int32_t* cls, const float* q,
                                   int64_t m, int64_t f, int64_t k, int64_t nq, const ContrastiveArgs& args) {
  check_inputs(cls, m, k, nq, args);
  const double T = args.temperature, scale = args.mean_reduction && m ? 1.0 / m : 1.0;
  double total = 0.0;
  std::vector<double> s(static_cast<size_t>(k * nq));
  for (int64_t i = 0; i < m; ++i) {
    const int64_t c = cls[i];
    for (int64_t j = 0; j < k * nq; ++j) {
      double dot = 0.0;
      for (int64_t t = 0; t < f; ++t) dot += static_cast<double>(a[i * f + t]) * q[j * f + t];
      s[j] = dot / T;
    }
    auto in_d = [&](int64_t j) { return args.denominator_all || j / nq != c; };
    double den = 0.0;
    for (int64_t j = 0; j < k * nq; ++j)
      if (in_d(j)) den += std::exp(s[j]);
    double li = 0.0;
    for (int64_t p = c * nq; p < (c + 1) * nq; ++p)
      li += args.log_ratio ? std::log(std::exp(s[p]) / den) : std::exp(s[p]) / den;
    li *= -1.0 / nq;
    total += li;
    if (!da) continue;
    // Gradient by the chain rule written directly on the definition (no shared algebra with
    // the fast kernel): dL_i/da = sum_j dL_i/ds_j * q_j / T.
    double pos = 0.0;
    for (int64_t p = c * nq; p < (c + 1) * nq; ++p) pos += std::exp(s[p]);
    for (int64_t j = 0; j < k * nq; ++j) {
      const bool jp = j / nq == c, jd = in_d(j);
      const double ej = std::exp(s[j]);
      double g;
      if (args.log_ratio) g = (jp ? -1.0 / nq : 0.0) + (jd ? ej / den : 0.0);
      else g = -1.0 / nq * ((jp ? ej / den : 0.0) - (jd ? pos * ej / (den * den) : 0.0));
      for (int64_t t = 0; t < f; ++t) da[i * f + t] += static_cast<float>(dloss * scale * g * q[j * f + t] / T);
    }
  }
  return total * scale;
}

}  // namespace comac::kernels
