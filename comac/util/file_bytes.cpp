#include "comac/util/file_bytes.h"

#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

#include "tensor/error.h"

namespace comac {

std::vector<unsigned char> read_file_bytes(const std::string& path, const char* what) {
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  COMAC_CHECK(f, what, " ", path, ": cannot open (", std::strerror(errno), ")");
  struct stat st {};
  COMAC_CHECK(::fstat(::fileno(f.get()), &st) == 0, what, " ", path, ": cannot stat (", std::strerror(errno), ")");
  COMAC_CHECK(S_ISREG(st.st_mode), what, " ", path, ": not a regular file");
  std::vector<unsigned char> bytes(static_cast<size_t>(st.st_size));
  COMAC_CHECK(std::fread(bytes.data(), 1, bytes.size(), f.get()) == bytes.size(), what, " ", path,
              ": read failed (", bytes.size(), " bytes expected)");
  return bytes;
}

}  // namespace comac
