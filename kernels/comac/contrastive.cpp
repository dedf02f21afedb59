#include "kernels/comac/contrastive.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "kernels/fast_exp.h"
#include "kernels/gemm.h"
#include "tensor/arena.h"
#include "tensor/error.h"
#include "tensor/threads.h"
#include "tensor/work_counter.h"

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
//   E = exp(S - shift)             E_c[i] += row sums        (per-class sums of the softmax)
//   W_c += E Q_t                   (GEMM: per-class exp-weighted sums of queue rows)
// Each row has two shifts, one for its own class's queue (the positives) and one for the
// other queues (the negatives), each >= that part's largest s_ij: the Cauchy-Schwarz bound
// |a_i| max|q| / T for both, or, when that bound is loose enough to underflow, each part's
// exact maximum from an extra pass. So every exp is in (0, 1], each part's sum holds a 1
// (no underflow to 0), and the negatives' sum is summed on its own, never taken as
// all - positives: when the positives outweigh the negatives by 1e12 and more (sharp
// temperatures, long anchors) that difference cancels to nothing. L_i and dL/da_i =
// (1/T) sum_c mult_c W_c (+ the positive mean for the log form) follow from the per-class
// sums and the shifts alone: the [M, K Nq] similarity matrix never exists.
// The roofline (tensor/work_counter.h): the queues' norms and sums (3 per queue value), the
// anchors' norms (2 per value), the similarities (2 f each) and their shifted exps and sums (3
// each), and with da the gradient's product (2 f per similarity); the exact-maximum pass some
// inputs need is not counted. a, cls and q read, da accumulated.
double class_contrastive_forward_backward(float* da, float dloss, const float* a, const int32_t* cls,
                                          const float* q, int64_t m, int64_t f, int64_t k, int64_t nq,
                                          const ContrastiveArgs& args) {
  work::Count counted(work::contraction(m * k * nq * f * (da ? 2 : 1),  // the similarities (and their gradient)
                                       work::kFloat * (m * f + m + k * nq * f + (da ? 2 * m * f : 0)),
                                       3 * k * nq * f + 2 * m * f + 3 * m * k * nq));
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
    const int32_t* cb = cls + i0;
    float* s = arena.alloc<float>(static_cast<size_t>(rows * kTile));
    float* shift_p = arena.alloc<float>(static_cast<size_t>(rows));  // the own class's queue
    float* shift_n = arena.alloc<float>(static_cast<size_t>(rows));  // the other queues
    double* esum = arena.alloc<double>(static_cast<size_t>(rows * k));       // [rows, K]
    float* w = grad ? arena.alloc<float>(static_cast<size_t>(k * rows * f)) : nullptr;  // [K, rows, F]
    bool exact = false;
    for (int64_t r = 0; r < rows; ++r) {
      shift_p[r] = shift_n[r] = static_cast<float>(row_norm(ab + r * f, f) * qmax * inv_t);
      exact |= shift_p[r] > 40.0f;  // e^(s - shift) could underflow: use the exact maxima
    }
    auto shift_of = [&](int64_t r, int64_t c) -> float& { return c == cb[r] ? shift_p[r] : shift_n[r]; };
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
      for (int64_t r = 0; r < rows; ++r) shift_p[r] = shift_n[r] = -INFINITY;
      for_each_tile([&](int64_t c, int64_t cols, const float*) {
        for (int64_t r = 0; r < rows; ++r) {
          float& sh = shift_of(r, c);
          for (int64_t j = 0; j < cols; ++j) sh = std::max(sh, s[r * cols + j]);
        }
      });
    }
    for (int64_t i = 0; i < rows * k; ++i) esum[i] = 0.0;
    if (grad)
      for (int64_t i = 0; i < k * rows * f; ++i) w[i] = 0.0f;
    for_each_tile([&](int64_t c, int64_t cols, const float* qt) {
      for (int64_t r = 0; r < rows; ++r) esum[r * k + c] += exp_shift_sum(s + r * cols, cols, shift_of(r, c));
      if (grad) gemm(w + c * rows * f, s, qt, {.M = rows, .N = f, .K = cols, .beta = 1.0f});
    });
    double acc = 0.0;
    for (int64_t r = 0; r < rows; ++r) {
      const int64_t c = cb[r];
      const float* ar = ab + r * f;
      const double sp = shift_p[r], sn = shift_n[r];
      double pos = esum[r * k + c], neg = 0.0;  // pos relative to e^sp, neg to e^sn
      for (int64_t cc = 0; cc < k; ++cc)
        if (cc != c) neg += esum[r * k + cc];
      // The denominator den relative to e^sd. With one shift for both parts the old sum over
      // every class (the same bits as before); else the larger part's shift, the other part
      // scaled down to it (it may flush to 0 there: it is then below the sum's last bit).
      double sd = sn, den = neg;
      if (args.denominator_all) {
        if (sp == sn) {
          den = 0.0;
          for (int64_t cc = 0; cc < k; ++cc) den += esum[r * k + cc];
        } else {
          sd = std::max(sp, sn);
          den = pos * std::exp(sp - sd) + neg * std::exp(sn - sd);
        }
      }
      const double ep = std::exp(sp - sd), en = std::exp(sn - sd);  // 1 where a shift is sd
      if (args.log_ratio) {
        // -(1/Nq) sum_p (s_p - log sum_D e^s) = -<a, mean_p q>/T + sd + log(den)
        double dot = 0.0;
        for (int64_t t = 0; t < f; ++t) dot += ar[t] * qsum[c * f + t];
        acc += -dot * inv_nq * inv_t + sd + std::log(den);
      } else {
        acc += -inv_nq * pos * ep / den;
      }
      if (!grad) continue;
      const double g = dloss * scale * inv_t;
      float* dr = da + (i0 + r) * f;
      for (int64_t cc = 0; cc < k; ++cc) {
        const bool in_p = cc == c, in_d = args.denominator_all || cc != c;
        // W_cc is relative to e^(its part's shift): ep for the positives, en for the others.
        double mult = 0.0;
        if (args.log_ratio) {
          if (in_d) mult = (in_p ? ep : en) / den;
        } else if (in_p) {
          // dL/ds_p = -(1/Nq) e^s_p / den (1 - [p in D] pos / den); 1 - pos/den is neg/den,
          // summed directly (it cancels when the positives outweigh the negatives)
          mult = -inv_nq * ep / den;
          if (in_d) mult *= neg * en / den;
        } else {
          mult = inv_nq * pos * ep * en / (den * den);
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
    auto in_p = [&](int64_t j) { return j / nq == c; };
    auto in_d = [&](int64_t j) { return args.denominator_all || !in_p(j); };
    // Everything in double over the whole similarity row, as logs where a sum of exps is
    // taken: log den = max_D s + log sum_D e^(s - max_D s), so no exp overflows or
    // underflows to 0 whatever the temperature and the anchors' norms.
    double dmax = -INFINITY;
    for (int64_t j = 0; j < k * nq; ++j)
      if (in_d(j)) dmax = std::max(dmax, s[j]);
    double den = 0.0;
    for (int64_t j = 0; j < k * nq; ++j)
      if (in_d(j)) den += std::exp(s[j] - dmax);
    const double log_den = dmax + std::log(den);
    // p_j = e^s_j / den; R = sum_P p_j (the printed ratio); for the all-queues denominator
    // 1 - R = sum over the other queues of p_j, summed as such.
    double ratio = 0.0, rest = 0.0;
    for (int64_t j = 0; j < k * nq; ++j) (in_p(j) ? ratio : rest) += std::exp(s[j] - log_den);
    double li = 0.0;
    for (int64_t p = c * nq; p < (c + 1) * nq; ++p) li += args.log_ratio ? s[p] - log_den : 0.0;
    li = args.log_ratio ? -li / nq : -ratio / nq;
    total += li;
    if (!da) continue;
    // Gradient by the chain rule written directly on the definition (no shared algebra with
    // the fast kernel): dL_i/da = sum_j dL_i/ds_j * q_j / T, with
    //   log:     dL_i/ds_j = -[j in P] / Nq + [j in D] p_j
    //   printed: dL_i/ds_j = -(1/Nq) ([j in P] p_j - [j in D] R p_j)
    // (both brackets for j in P with the all-queues denominator: -(1/Nq) p_j (1 - R)).
    for (int64_t j = 0; j < k * nq; ++j) {
      const bool jp = in_p(j), jd = in_d(j);
      const double pj = std::exp(s[j] - log_den);
      double g;
      if (args.log_ratio) g = (jp ? -1.0 / nq : 0.0) + (jd ? pj : 0.0);
      else if (jp) g = -1.0 / nq * pj * (jd ? rest : 1.0);
      else g = 1.0 / nq * ratio * pj;
      for (int64_t t = 0; t < f; ++t) da[i * f + t] += static_cast<float>(dloss * scale * g * q[j * f + t] / T);
    }
  }
  return total * scale;
}

}  // namespace comac::kernels
