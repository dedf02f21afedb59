// Metadata the exports for peers/ carry (comac export-frame, comac flops --export): the 3D net's
// voxelisation, which the PyTorch side needs to voxelise the frame as Net3D does.
#pragma once
#include <cstdio>
#include <string>

#include "autograd/checkpoint.h"
#include "comac/models/preset.h"

namespace comac::cli {

inline void put_voxel_meta(ag::Checkpoint& ck, const models::Preset& preset) {
  const sparse::VoxelizeOptions& vo = preset.net3d.scn.voxelize;
  char sc[32];
  std::snprintf(sc, sizeof sc, "%.9g", static_cast<double>(vo.scale));
  ck.set_meta("export.scale", sc);
  ck.set_meta("export.full_scale", std::to_string(vo.full_scale));
}

}  // namespace comac::cli
