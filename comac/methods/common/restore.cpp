#include "comac/methods/common/restore.h"

namespace comac::methods {

int64_t stochastic_restore(ag::Module& model, const ag::Module& source, float p, Rng& rng) {
  auto mine = model.named_parameters(), src = source.named_parameters();
  COMAC_CHECK(mine.size() == src.size(), "stochastic_restore: ", mine.size(), " parameters vs ", src.size());
  int64_t n = 0;
  for (size_t i = 0; i < mine.size(); ++i) {
    if (!mine[i].param->requires_grad()) continue;
    float* w = mine[i].param->value().data();
    const float* s = src[i].param->value().data();
    for (int64_t j = 0, m = mine[i].param->value().numel(); j < m; ++j)
      if (rng.uniform() < p) {
        w[j] = s[j];
        ++n;
      }
  }
  return n;
}

int64_t stochastic_restore(models::SourceModel& model, const models::SourceModel& source, float p, Rng& rng) {
  const int64_t n = stochastic_restore(*model.net2d, *source.net2d, p, rng);
  return n + stochastic_restore(*model.net3d, *source.net3d, p, rng);
}

}  // namespace comac::methods
