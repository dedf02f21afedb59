// File writes every layer shares (checkpoints, results, JSON), here at the base so that the
// command line and the JSON code need not reach into autograd for them.
#pragma once
#include <string>
#include <vector>

namespace comac {

// Writes `bytes` to `path` atomically: a temp file beside it, fsync, rename, fsync of the
// folder. The old file stays intact until the new one is complete.
void write_file_atomic(const std::string& path, const std::string& bytes);

// The whole of the regular file at `path`, for the readers that then parse from memory (so the
// fuzz targets and the files take the same path). A missing or unreadable file, a folder (whose
// size a plain fopen + ftell reports as 2^63 - 1), any other file that is not a regular one, or
// a failed read is a comac::Error naming `what` (e.g. "checkpoint") and the path.
std::string read_file(const std::string& path, const std::string& what);
std::vector<unsigned char> read_file_bytes(const std::string& path, const std::string& what);

}  // namespace comac
