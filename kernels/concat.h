// Concatenation of two tensors viewed as [outer, na] and [outer, nb] into [outer, na + nb]:
// NCHW along channels is outer = N, na = C1 * H * W, nb = C2 * H * W; rows [N, C1] + [N, C2]
// is outer = N, na = C1, nb = C2. The backward splits (accumulating).
#pragma once
#include <cstdint>

namespace comac::kernels {

// y [outer, na + nb] from a [outer, na], b [outer, nb].
void concat_forward(float* y, const float* a, const float* b, int64_t outer, int64_t na, int64_t nb);
// da [outer, na] += dy[:, :na], db [outer, nb] += dy[:, na:]; da or db may be null.
void concat_backward(float* da, float* db, const float* dy, int64_t outer, int64_t na, int64_t nb);

void concat_forward_reference(float* y, const float* a, const float* b, int64_t outer, int64_t na, int64_t nb);
void concat_backward_reference(float* da, float* db, const float* dy, int64_t outer, int64_t na, int64_t nb);

}  // namespace comac::kernels
