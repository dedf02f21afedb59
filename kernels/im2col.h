// im2col / col2im over a band of output rows of one image, the data movement under the
// conv2d GEMMs. For output rows [oh0, oh1) the column matrix is
//   col[(ci * Kh + kh) * Kw + kw][(oh - oh0) * Wo + ow] = x[ci, oh*sh - ph + kh, ow*sw - pw + kw]
// (zero outside the image), row length P = (oh1 - oh0) * Wo. Channels [ci0, ci0 + nci) only,
// so that a work item can handle a slice of the rows.
#pragma once
#include <cstdint>

#include "kernels/conv_shape.h"

namespace comac::kernels {

// col[nci * Kh * Kw, P] = the band's columns of x_n[Ci, H, W] (overwrites col).
void im2col_band(float* col, const float* x_n, const Conv2dShape& s, int64_t oh0, int64_t oh1, int64_t ci0,
                 int64_t nci);
// dx_n[Ci, H, W] += the band's columns scattered back (the adjoint of im2col_band).
void col2im_band(float* dx_n, const float* col, const Conv2dShape& s, int64_t oh0, int64_t oh1, int64_t ci0,
                 int64_t nci);

}  // namespace comac::kernels
