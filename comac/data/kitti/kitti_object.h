// KITTI object-detection layout: root/{velodyne/NNNNNN.bin, image_2/NNNNNN.png,
// calib/NNNNNN.txt}; projection P2 * R0_rect * Tr_velo_to_cam. No per-point labels.
#pragma once
#include <string>

#include "comac/data/frame.h"
#include "comac/data/kitti/calib.h"

namespace comac::data::kitti {

// Frame `index` with its image and the points in view (labels undefined). `sequence` names it.
void load_kitti_object_frame(const std::string& root, int64_t index, Frame& out, Calib* calib_out = nullptr,
                             const std::string& sequence = "kitti-object");

}  // namespace comac::data::kitti
