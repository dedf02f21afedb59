#include "kernels/comac/contrastive.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "kernels/gemm.h"
#include "tensor/arena.h"
#include "tensor/error.h"
#include "tensor/threads.h"

namespace comac::kernels {

namespace {
constexpr int64_t kBlock = 32;  // anchors per block: [32, 45056] floats = 5.8 MB of scratch

void check_inputs(const int32_t* cls, int64_t m, int64_t k, int64_t nq, const ContrastiveArgs& args) {
  COMAC_CHECK(k >= 2, "class_contrastive: ", k, " classes; negatives need at least 2");
  COMAC_CHECK(nq >= 1, "class_contrastive: empty queues");
  COMAC_CHECK(args.temperature > 0.0f, "class_contrastive: temperature ", args.temperature, " must be positive");
  for (int64_t i = 0; i < m; ++i)
    COMAC_CHECK(cls[i] >= 0 && cls[i] < k, "class_contrastive: anchor ", i, " has class ", cls[i], " outside [0, ",
                k, ")");
}

// Loss of one anchor and, in g (its row of similarities, overwritten), dL_i/ds_ij, from the
// scaled similarities s (= <a, q> / T) of that anchor against all K * Nq queue entries.
double anchor_loss_and_grad(float* s, int64_t c, int64_t k, int64_t nq, const ContrastiveArgs& args, bool grad) {
  const int64_t n = k * nq;
  float mx = s[0];
  for (int64_t j = 1; j < n; ++j) mx = std::max(mx, s[j]);
  // Per-class sums of exp(s - max) (class order fixed: deterministic).
  double pos = 0.0, neg = 0.0, pos_s = 0.0;
  for (int64_t cc = 0; cc < k; ++cc) {
    float* sc = s + cc * nq;
    double e = 0.0;
    for (int64_t j = 0; j < nq; ++j) {
      float v = std::exp(sc[j] - mx);
      if (cc == c) pos_s += sc[j];
      e += v;
      if (grad) sc[j] = v;  // keep exp(s - max) for the gradient
    }
    (cc == c ? pos : neg) += e;
  }
  const double den = args.denominator_all ? pos + neg : neg;
  const double inv_nq = 1.0 / static_cast<double>(nq);
  double loss;
  if (args.log_ratio) {
    // -(1/Nq) sum_p (s_p - log sum_D exp(s)) = -(mean_p s_p) + max + log(den)
    loss = -pos_s * inv_nq + mx + std::log(den);
  } else {
    loss = -inv_nq * pos / den;
  }
  if (!grad) return loss;
  // dL/ds_j for each membership (j in P, j in D): written over the stored exp values e_j.
  for (int64_t cc = 0; cc < k; ++cc) {
    const bool in_p = cc == c, in_d = args.denominator_all || cc != c;
    float* gc = s + cc * nq;
    for (int64_t j = 0; j < nq; ++j) {
      const double e = gc[j];
      double g = 0.0;
      if (args.log_ratio) {
        if (in_p) g -= inv_nq;
        if (in_d) g += e / den;
      } else {
        if (in_p) g -= inv_nq * e / den;
        if (in_d) g += inv_nq * pos * e / (den * den);
      }
      gc[j] = static_cast<float>(g);
    }
  }
  return loss;
}
}  // namespace

double class_contrastive_forward_backward(float* da, float dloss, const float* a, const int32_t* cls,
                                          const float* q, int64_t m, int64_t f, int64_t k, int64_t nq,
                                          const ContrastiveArgs& args) {
  check_inputs(cls, m, k, nq, args);
  if (m == 0) return 0.0;
  const int64_t n = k * nq, blocks = (m + kBlock - 1) / kBlock;
  const float inv_t = 1.0f / args.temperature;
  const double scale = args.mean_reduction ? 1.0 / static_cast<double>(m) : 1.0;
  std::vector<double> block_loss(static_cast<size_t>(blocks), 0.0);
#pragma omp parallel for num_threads(comac::num_threads()) schedule(static)
  for (int64_t b = 0; b < blocks; ++b) {
    Arena& arena = thread_arena();
    Arena::Scope scope(arena);
    const int64_t i0 = b * kBlock, rows = std::min(kBlock, m - i0);
    float* s = arena.alloc<float>(static_cast<size_t>(rows * n));
    gemm(s, a + i0 * f, q, {.M = rows, .N = n, .K = f, .trans_b = true, .alpha = inv_t});
    double acc = 0.0;
    for (int64_t r = 0; r < rows; ++r) acc += anchor_loss_and_grad(s + r * n, cls[i0 + r], k, nq, args, da != nullptr);
    block_loss[b] = acc;
    if (da) {  // da_block += (dloss * scale / T) * G q
      gemm(da + i0 * f, s, q,
           {.M = rows, .N = f, .K = n, .alpha = static_cast<float>(dloss * scale * inv_t), .beta = 1.0f});
    }
  }
  double loss = 0.0;
  for (double v : block_loss) loss += v;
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
