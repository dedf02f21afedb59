// xMUDA's training crop (semantic_kitti_dataloader.py): a bottom crop of crop_w x crop_h with
// left = int(u * (W + 1 - crop_w)), top = H - crop_h, u ~ U(0, 1); points whose pixel falls
// outside are dropped, the others keep their order with pixels shifted into the crop.
#pragma once
#include "comac/data/frame.h"

namespace comac::data {

struct CropWindow {
  int64_t top = 0, left = 0, height = 0, width = 0;
};

// The window for an image of height x width; a frame smaller than the crop is a comac::Error.
CropWindow bottom_crop_window(int64_t height, int64_t width, float u, int64_t crop_w = 480, int64_t crop_h = 302);
// Crops image, label image, depth, and the points with their pixels, labels, raw labels.
Frame crop_frame(const Frame& in, const CropWindow& window);
inline Frame bottom_crop(const Frame& in, float u, int64_t crop_w = 480, int64_t crop_h = 302) {
  return crop_frame(in, bottom_crop_window(in.height, in.width, u, crop_w, crop_h));
}

}  // namespace comac::data
