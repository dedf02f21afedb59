#include "comac/models/net2d.h"


namespace comac::models {

Net2D::Net2D(const Net2DConfig& cfg, Rng& rng)
    : cfg_(cfg), unet_(cfg.unet, rng), head_(cfg.unet.feature_dim(), cfg.classes, rng) {
  register_module("net", &unet_);
  register_module("head", &head_);
  if (cfg.dual_head) {
    head2_ = std::make_unique<ag::Linear>(cfg.unet.feature_dim(), cfg.classes, rng);
    register_module("head2", head2_.get());
  }
}

NetOutput Net2D::forward(const Tensor& image, const IntTensor& pixels) {
  Tensor img = image.dim() == 3 ? image.reshape({1, image.size(0), image.size(1), image.size(2)}) : image;
  check_ndim(pixels, 2, "Net2D pixels");
  const int64_t H = img.size(2), W = img.size(3);
  for (int64_t i = 0; i < pixels.size(0); ++i) {
    const int32_t r = pixels[2 * i], c = pixels[2 * i + 1];
    COMAC_CHECK(r >= 0 && r < H && c >= 0 && c < W, "Net2D: point ", i, " at pixel (", r, ", ", c,
                ") outside the ", H, " x ", W, " image");
  }
  NetOutput out;
  // The map is the padded size; pixels index its top-left H x W part, which is the image.
  out.features = unet_.forward_at(img, pixels);
  out.logits = head_.forward(out.features);
  if (head2_) out.logits2 = head2_->forward(out.features);
  return out;
}

}  // namespace comac::models
