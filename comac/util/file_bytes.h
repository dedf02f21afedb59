// Whole-file reads for the loaders, which then parse from memory (so the fuzz targets and the
// files take the same path).
#pragma once
#include <string>
#include <vector>

namespace comac {

// Reads a whole regular file. A missing or unreadable file, or one that is not a regular file
// (a folder reports a size of 2^63 - 1), is a comac::Error naming `what` and the path.
std::vector<unsigned char> read_file_bytes(const std::string& path, const char* what);

}  // namespace comac
