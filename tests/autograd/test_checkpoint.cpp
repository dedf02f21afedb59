#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "autograd/checkpoint.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::ag;

namespace {
struct Net : Module {
  Parameter w;
  Tensor stat;
  explicit Net(int64_t n = 4) {
    w.init(Tensor::zeros({n, 3}), ParamKind::Weight);
    stat = Tensor::zeros({n});
    register_parameter("w", &w);
    register_buffer("stat", &stat);
  }
};
std::string read_all(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}
void write_all(const std::string& p, const std::string& s) {
  std::ofstream f(p, std::ios::binary);
  f << s;
}
std::string error_of(const std::string& path) {
  try {
    Checkpoint::load(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Checkpoint, RoundTripModuleOptimizerLongsMeta) {
  std::string dir = test::temp_dir("ckpt");
  Rng rng(5);
  Net a;
  a.w.value().copy_from(test::random_tensor({4, 3}, rng));
  a.stat.copy_from(test::random_tensor({4}, rng));
  Adam opt(a.parameters());
  a.w.grad().fill(0.3f);
  opt.step();
  Checkpoint ck;
  ck.put_module("net", a);
  ck.put_optimizer("opt", opt);
  LongTensor l = LongTensor::empty({3});
  l[0] = -1;
  l[1] = int64_t{1} << 50;
  l[2] = 7;
  ck.put_long("rng", l);
  ck.set_meta("config", "{\"preset\": \"embedded\"}");
  ck.save(dir + "/a.ckpt");

  Checkpoint r = Checkpoint::load(dir + "/a.ckpt");
  Net b;
  r.load_module("net", b);
  EXPECT_TRUE(test::bitwise_equal(b.w.value(), a.w.value()));
  EXPECT_TRUE(test::bitwise_equal(b.stat, a.stat));
  Adam opt2(b.parameters());
  r.load_optimizer("opt", opt2);
  EXPECT_EQ(opt2.steps(), 1);
  EXPECT_EQ(r.get_long("rng")[1], int64_t{1} << 50);
  EXPECT_EQ(r.meta("config"), "{\"preset\": \"embedded\"}");
  EXPECT_FALSE(std::filesystem::exists(dir + "/a.ckpt.tmp." + std::to_string(::getpid())));
}

TEST(Checkpoint, BadFilesAreClearErrors) {
  std::string dir = test::temp_dir("ckpt-bad");
  Net a;
  Checkpoint ck;
  ck.put_module("net", a);
  ck.save(dir + "/good.ckpt");
  std::string good = read_all(dir + "/good.ckpt");

  write_all(dir + "/trunc.ckpt", good.substr(0, good.size() - 13));
  std::string e = error_of(dir + "/trunc.ckpt");
  EXPECT_NE(e.find("trunc.ckpt"), std::string::npos) << e;
  EXPECT_NE(e.find("truncated or corrupt"), std::string::npos) << e;

  std::string flipped = good;
  flipped[flipped.size() / 2] ^= 0x10;
  write_all(dir + "/flip.ckpt", flipped);
  EXPECT_NE(error_of(dir + "/flip.ckpt").find("checksum"), std::string::npos);

  write_all(dir + "/empty.ckpt", "");
  EXPECT_NE(error_of(dir + "/empty.ckpt").find("too short"), std::string::npos);
  write_all(dir + "/junk.ckpt", std::string(100, 'x'));
  EXPECT_NE(error_of(dir + "/junk.ckpt").find("bad magic"), std::string::npos);
  EXPECT_NE(error_of(dir + "/missing.ckpt").find("cannot open"), std::string::npos);
  // A folder (e.g. checkpoints/embedded for checkpoints/embedded/source.ckpt) is named as such,
  // not a stream error from the standard library.
  const std::string folder = error_of(dir);
  EXPECT_NE(folder.find("checkpoint " + dir + ": is a folder, not a regular file"), std::string::npos) << folder;

  // Shape mismatch names the file and the tensor.
  Net wide(5);
  try {
    Checkpoint::load(dir + "/good.ckpt").load_module("net", wide);
    FAIL();
  } catch (const Error& ex) {
    std::string m = ex.what();
    EXPECT_NE(m.find("good.ckpt"), std::string::npos) << m;
    EXPECT_NE(m.find("net.w"), std::string::npos) << m;
    EXPECT_NE(m.find("[4, 3]"), std::string::npos) << m;
  }
}
