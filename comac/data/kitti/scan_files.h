// Raw KITTI / SemanticKITTI per-scan files: velodyne .bin (little-endian float32 x, y, z,
// remission, 16 bytes a point) and .label (uint32 a point: semantic id in the low 16 bits,
// instance id in the high 16 bits).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "tensor/file_io.h"
#include "tensor/tensor.h"

namespace comac::data::kitti {

// [N, 4]. A size that is not a multiple of 16 or a non-finite value is a comac::Error naming
// the file (and the point).
Tensor read_velodyne(const std::string& path);
// The same from bytes in memory; `what` names the source in errors ("velodyne scan <what>").
Tensor parse_velodyne(const unsigned char* data, size_t size, const std::string& what);
void write_velodyne(const std::string& path, const Tensor& points);

// The semantic ids (low 16 bits). `expected_count` >= 0: the scan's point count; a file with
// another count is a comac::Error naming the file and both counts.
std::vector<uint32_t> read_labels(const std::string& path, int64_t expected_count);
std::vector<uint32_t> parse_labels(const unsigned char* data, size_t size, int64_t expected_count,
                                   const std::string& what);
void write_labels(const std::string& path, const std::vector<uint32_t>& raw_ids);

using ::comac::read_file_bytes;  // tensor/file_io.h

}  // namespace comac::data::kitti
