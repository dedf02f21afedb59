#include "kernels/conv2d_reference.h"

namespace comac::kernels {

void conv2d_forward_reference(float* y, const float* x, const float* w, const float* b, const Conv2dShape& s) {
  conv2d_check(s);
  const int64_t Ho = s.Ho(), Wo = s.Wo();
  for (int64_t n = 0; n < s.N; ++n)
    for (int64_t co = 0; co < s.Co; ++co)
      for (int64_t oh = 0; oh < Ho; ++oh)
        for (int64_t ow = 0; ow < Wo; ++ow) {
          double acc = b ? b[co] : 0.0;
          for (int64_t ci = 0; ci < s.Ci; ++ci)
            for (int64_t kh = 0; kh < s.Kh; ++kh) {
              const int64_t ih = oh * s.stride_h - s.pad_h + kh;
              if (ih < 0 || ih >= s.H) continue;
              for (int64_t kw = 0; kw < s.Kw; ++kw) {
                const int64_t iw = ow * s.stride_w - s.pad_w + kw;
                if (iw < 0 || iw >= s.W) continue;
                acc += static_cast<double>(w[((co * s.Ci + ci) * s.Kh + kh) * s.Kw + kw]) *
                       x[((n * s.Ci + ci) * s.H + ih) * s.W + iw];
              }
            }
          y[((n * s.Co + co) * Ho + oh) * Wo + ow] = static_cast<float>(acc);
        }
}

// Gathers, for each input pixel, the output pixels whose window covers it (an independent
// formulation from the fast kernel's scatter).
void conv2d_backward_input_reference(float* dx, const float* dy, const float* w, const Conv2dShape& s) {
  conv2d_check(s);
  const int64_t Ho = s.Ho(), Wo = s.Wo();
  for (int64_t n = 0; n < s.N; ++n)
    for (int64_t ci = 0; ci < s.Ci; ++ci)
      for (int64_t ih = 0; ih < s.H; ++ih)
        for (int64_t iw = 0; iw < s.W; ++iw) {
          double acc = 0.0;
          for (int64_t kh = 0; kh < s.Kh; ++kh) {
            const int64_t th = ih + s.pad_h - kh;  // = oh * stride_h
            if (th < 0 || th % s.stride_h || th / s.stride_h >= Ho) continue;
            for (int64_t kw = 0; kw < s.Kw; ++kw) {
              const int64_t tw = iw + s.pad_w - kw;
              if (tw < 0 || tw % s.stride_w || tw / s.stride_w >= Wo) continue;
              const int64_t oh = th / s.stride_h, ow = tw / s.stride_w;
              for (int64_t co = 0; co < s.Co; ++co)
                acc += static_cast<double>(w[((co * s.Ci + ci) * s.Kh + kh) * s.Kw + kw]) *
                       dy[((n * s.Co + co) * Ho + oh) * Wo + ow];
            }
          }
          float& d = dx[((n * s.Ci + ci) * s.H + ih) * s.W + iw];
          d = static_cast<float>(d + acc);
        }
}

void conv2d_backward_weight_reference(float* dw, float* db, const float* dy, const float* x, const Conv2dShape& s) {
  conv2d_check(s);
  const int64_t Ho = s.Ho(), Wo = s.Wo();
  for (int64_t co = 0; co < s.Co; ++co) {
    for (int64_t ci = 0; ci < s.Ci; ++ci)
      for (int64_t kh = 0; kh < s.Kh; ++kh)
        for (int64_t kw = 0; kw < s.Kw; ++kw) {
          double acc = 0.0;
          for (int64_t n = 0; n < s.N; ++n)
            for (int64_t oh = 0; oh < Ho; ++oh) {
              const int64_t ih = oh * s.stride_h - s.pad_h + kh;
              if (ih < 0 || ih >= s.H) continue;
              for (int64_t ow = 0; ow < Wo; ++ow) {
                const int64_t iw = ow * s.stride_w - s.pad_w + kw;
                if (iw < 0 || iw >= s.W) continue;
                acc += static_cast<double>(dy[((n * s.Co + co) * Ho + oh) * Wo + ow]) *
                       x[((n * s.Ci + ci) * s.H + ih) * s.W + iw];
              }
            }
          float& d = dw[((co * s.Ci + ci) * s.Kh + kh) * s.Kw + kw];
          d = static_cast<float>(d + acc);
        }
    if (db) {
      double acc = 0.0;
      for (int64_t n = 0; n < s.N; ++n)
        for (int64_t p = 0; p < Ho * Wo; ++p) acc += dy[(n * s.Co + co) * Ho * Wo + p];
      db[co] = static_cast<float>(db[co] + acc);
    }
  }
}

}  // namespace comac::kernels
