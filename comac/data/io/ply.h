// Binary little-endian PLY of a point cloud: x, y, z, intensity (float), red, green, blue (uchar),
// label (int). Opens in MeshLab / CloudCompare / Blender coloured by the given colours.
#pragma once
#include <string>
#include <vector>

#include "comac/data/classes.h"
#include "tensor/tensor.h"

namespace comac::data {

// points [N, 4]; colours one per point; labels [N] (class index or -100) or undefined.
void write_ply(const std::string& path, const Tensor& points, const std::vector<Rgb8>& colours,
               const IntTensor& labels);

}  // namespace comac::data
