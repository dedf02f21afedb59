// The camera geometry a frame needs, whoever made it: the KITTI reader parses it from
// calib.txt, the simulator builds it from its sensor rig.
#pragma once
#include "comac/data/geometry/matrix.h"

namespace comac::data {

// The calibration a frame needs: the camera projection and LiDAR -> camera transform.
struct Calib {
  Mat34 P2{};           // rectified camera 2 projection
  Mat44 velo_to_cam{};  // LiDAR -> (rectified) camera 0, including R0_rect where the layout has it
  // P2 * velo_to_cam: LiDAR point [x y z 1] -> homogeneous pixel [u w, v w, w].
  Mat34 projection() const { return mul34_44(P2, velo_to_cam); }
};

}  // namespace comac::data
