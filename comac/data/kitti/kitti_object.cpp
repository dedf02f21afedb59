#include "comac/data/kitti/kitti_object.h"

#include "comac/data/io/png.h"
#include "comac/data/kitti/scan_files.h"
#include "comac/data/kitti/semantic_kitti.h"

namespace comac::data::kitti {

void load_kitti_object_frame(const std::string& root, int64_t index, Frame& out, Calib* calib_out,
                             const std::string& sequence) {
  Calib calib = read_object_calib(root + "/calib/" + frame_file(index, "txt"));
  const std::string bin = root + "/velodyne/" + frame_file(index, "bin");
  Tensor scan = read_velodyne(bin);
  out.image = read_png_image(root + "/image_2/" + frame_file(index, "png"));
  // The class set is unused without labels.
  fill_points_in_view(out, scan, nullptr, calib.projection(), out.image.size(1), out.image.size(2),
                      s2s_classes(), bin);
  out.label_image = IntTensor();
  out.depth = Tensor();
  out.sequence = sequence;
  out.index = index;
  if (calib_out) *calib_out = calib;
}

}  // namespace comac::data::kitti
