// The checkpoint reader (ag::Checkpoint::parse, what Checkpoint::load runs on a file's bytes).
// Each input is read twice: as it is (the checksum and magic checks), and with its last 8 bytes
// replaced by the right checksum, so that mutations reach the parser behind the checksum.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "autograd/checkpoint.h"
#include "tensor/error.h"

using namespace comac;

namespace {
void read_all(const std::string& bytes) {
  try {
    ag::Checkpoint ck = ag::Checkpoint::parse(bytes, "fuzz.ckpt");
    for (const std::string& name : ck.names()) {
      if (ck.has(name)) {
        const Tensor& t = ck.get(name);
        if (t.numel() > 0) (void)t[t.numel() - 1];
      } else {
        const LongTensor& t = ck.get_long(name);
        if (t.numel() > 0) (void)t[t.numel() - 1];
      }
    }
  } catch (const Error&) {
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
  read_all(bytes);
  if (bytes.size() >= 16) {
    uint64_t sum = ag::checksum64(bytes.data(), bytes.size() - 8);
    std::memcpy(bytes.data() + bytes.size() - 8, &sum, 8);
    read_all(bytes);
  }
  return 0;
}
