// The numbers of one line of a KITTI text file (calib.txt after its key, poses.txt whole):
// finite doubles separated by spaces or tabs. Shared so both files reject the same input.
#pragma once
#include <string>
#include <vector>

namespace comac::data::kitti {

// Parses [p, end) (a NUL byte inside is not its end). Anything that is not a finite number
// is a comac::Error "<where>: '<text>' is not a finite number".
std::vector<double> parse_number_line(const char* p, const char* end, const std::string& where);

}  // namespace comac::data::kitti
