// SHA-256 (FIPS 180-4), for content hashes a user can check with `sha256sum`: the checkpoint a
// run adapted from, and the identity of a planned run (comac table --plan names each run's
// result file by it).
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>

namespace comac {

class Sha256 {
 public:
  Sha256();
  void update(const void* data, size_t bytes);
  std::string hex();  // the digest as 64 lowercase hex digits; ends the hash

 private:
  void block(const unsigned char* p);
  uint32_t h_[8];
  unsigned char buf_[64];
  size_t fill_ = 0;
  uint64_t total_ = 0;
};

std::string sha256_hex(const std::string& bytes);
// The hash of a whole file, read in pieces; a missing or unreadable file is a comac::Error
// naming `what` and the path.
std::string sha256_file(const std::string& path, const char* what);

}  // namespace comac
