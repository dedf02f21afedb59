#include "autograd/gradcheck.h"

#include <cmath>

#include "autograd/tape.h"
#include "tensor/random.h"

namespace comac::ag {

GradcheckResult gradcheck(const VarFunction& f, const std::vector<Tensor>& inputs, const GradcheckOptions& opt,
                          const std::vector<bool>& wrt) {
  auto checked = [&](size_t i) { return wrt.empty() || wrt[i]; };
  std::vector<Tensor> xs;
  for (auto& t : inputs) xs.push_back(t.clone());

  // Analytic: backward of <f(x), R>.
  std::vector<Var> leaves;
  for (size_t i = 0; i < xs.size(); ++i) leaves.emplace_back(xs[i], checked(i));
  Var y = f(leaves);
  Rng rng(opt.seed);
  Tensor R = Tensor::empty(y.shape());
  for (int64_t i = 0; i < R.numel(); ++i) R[i] = rng.uniform(-1.0f, 1.0f);
  tape().backward(y, R);

  auto contract = [&]() {
    NoGradGuard g;
    std::vector<Var> in;
    for (auto& t : xs) in.emplace_back(t, false);
    Var out = f(in);
    double s = 0.0;
    for (int64_t i = 0; i < R.numel(); ++i) s += static_cast<double>(out.value()[i]) * R[i];
    return s;
  };

  GradcheckResult res;
  for (size_t i = 0; i < xs.size(); ++i) {
    if (!checked(i)) continue;
    const Tensor& ga = leaves[i].grad();
    for (int64_t j = 0; j < xs[i].numel(); ++j) {
      const float orig = xs[i][j];
      xs[i][j] = orig + opt.eps;
      const double lp = contract();
      xs[i][j] = orig - opt.eps;
      const double lm = contract();
      xs[i][j] = orig;
      const double numeric = (lp - lm) / (2.0 * opt.eps);
      const double analytic = ga.defined() ? ga[j] : 0.0;
      const double err = std::fabs(analytic - numeric);
      res.checked++;
      if (err > res.max_abs_error || !std::isfinite(err)) {
        res.max_abs_error = std::isfinite(err) ? err : INFINITY;
        res.worst = str("input ", i, " [", j, "]: analytic ", analytic, ", numeric ", numeric);
      }
      if (!(err <= opt.atol + opt.rtol * std::fabs(numeric))) res.ok = false;
    }
  }
  return res;
}

}  // namespace comac::ag
