#include "comac/methods/common/state_io.h"

#include "tensor/error.h"

namespace comac::methods {

void put_rng(ag::Checkpoint& ck, const std::string& name, const Rng& rng) {
  LongTensor t = LongTensor::empty({4});
  auto s = rng.state();
  for (int j = 0; j < 4; ++j) t[j] = static_cast<int64_t>(s[j]);
  ck.put_long(name, t);
}

void load_rng(const ag::Checkpoint& ck, const std::string& name, Rng& rng) {
  const LongTensor& t = ck.get_long(name);
  COMAC_CHECK(t.numel() == 4, "generator state '", name, "' has ", t.numel(), " words, expected 4");
  rng.set_state({static_cast<uint64_t>(t[0]), static_cast<uint64_t>(t[1]), static_cast<uint64_t>(t[2]),
                 static_cast<uint64_t>(t[3])});
}

void put_counters(ag::Checkpoint& ck, const std::string& name, std::initializer_list<int64_t> values) {
  LongTensor t = LongTensor::empty({static_cast<int64_t>(values.size())});
  int64_t i = 0;
  for (int64_t v : values) t[i++] = v;
  ck.put_long(name, t);
}

std::vector<int64_t> load_counters(const ag::Checkpoint& ck, const std::string& name, size_t count) {
  const LongTensor& t = ck.get_long(name);
  COMAC_CHECK(static_cast<size_t>(t.numel()) == count, "counters '", name, "' hold ", t.numel(), " values, expected ",
              count);
  return std::vector<int64_t>(t.data(), t.data() + t.numel());
}

}  // namespace comac::methods
