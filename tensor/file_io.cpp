#include "tensor/file_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "tensor/error.h"

namespace comac {

void write_file_atomic(const std::string& path, const std::string& bytes) {
  std::string tmp = path + ".tmp." + std::to_string(::getpid());
  int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  COMAC_CHECK(fd >= 0, "cannot write ", tmp, ": ", std::strerror(errno));
  size_t done = 0;
  while (done < bytes.size()) {
    ssize_t w = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      int e = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      throw Error(str("cannot write ", tmp, ": ", std::strerror(e)));
    }
    done += static_cast<size_t>(w);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    int e = errno;
    ::unlink(tmp.c_str());
    throw Error(str("cannot flush ", tmp, ": ", std::strerror(e)));
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    int e = errno;
    ::unlink(tmp.c_str());
    throw Error(str("cannot rename ", tmp, " to ", path, ": ", std::strerror(e)));
  }
  std::string dir = path.find('/') == std::string::npos ? "." : path.substr(0, path.rfind('/'));
  if (dir.empty()) dir = "/";
  int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

namespace {
// One reader for both buffer kinds (std::string, std::vector<unsigned char>).
template <class Buffer>
Buffer read_whole(const std::string& path, const std::string& what) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  COMAC_CHECK(fd >= 0, what, " ", path, ": cannot open (", std::strerror(errno), ")");
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  COMAC_CHECK(::fstat(fd, &st) == 0, what, " ", path, ": cannot stat (", std::strerror(errno), ")");
  COMAC_CHECK(!S_ISDIR(st.st_mode), what, " ", path, ": is a folder, not a regular file");
  COMAC_CHECK(S_ISREG(st.st_mode), what, " ", path, ": not a regular file");
  Buffer bytes(static_cast<size_t>(st.st_size), 0);
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t r = ::read(fd, bytes.data() + done, bytes.size() - done);
    if (r < 0 && errno == EINTR) continue;
    COMAC_CHECK(r >= 0, what, " ", path, ": read failed (", std::strerror(errno), ")");
    COMAC_CHECK(r > 0, what, " ", path, ": read failed (", st.st_size, " bytes expected, ", done, " read)");
    done += static_cast<size_t>(r);
  }
  return bytes;
}
}  // namespace

std::string read_file(const std::string& path, const std::string& what) {
  return read_whole<std::string>(path, what);
}

std::vector<unsigned char> read_file_bytes(const std::string& path, const std::string& what) {
  return read_whole<std::vector<unsigned char>>(path, what);
}

}  // namespace comac
