// Regressions for the JSON, preset and checkpoint readers' bad-input findings (fuzz/ and the
// review that wrote the fuzz targets): each input once crashed, was undefined behaviour,
// allocated without bound or was silently accepted, and must now be a comac::Error naming
// what and where.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <functional>
#include <string>

#include "autograd/checkpoint.h"
#include "comac/models/preset.h"
#include "comac/util/json.h"
#include "tensor/error.h"
#include "tensor/file_io.h"
#include "tests/support/error_text.h"
#include "tests/support/test_support.h"

using namespace comac;
namespace fs = std::filesystem;

namespace {

// The embedded preset's JSON with one key of one section replaced.
json::Value preset_with(const std::string& section, const std::string& key, json::Value v) {
  json::Value doc = models::preset_to_json(models::load_preset("embedded"));
  if (section.empty()) {
    doc[key] = std::move(v);
  } else {
    doc[section][key] = std::move(v);
  }
  return doc;
}

template <class T>
void put_pod(std::string& s, T v) {
  s.append(reinterpret_cast<const char*>(&v), sizeof(T));
}
// A checkpoint file's bytes with one tensor record, the checksum made right.
std::string checkpoint_with_tensor(const std::string& name, uint8_t dtype, std::vector<int64_t> dims,
                                   size_t data_bytes, const std::string& before = "") {
  std::string s = "COMACCKP";
  put_pod<uint32_t>(s, 1);
  put_pod<uint32_t>(s, 0);
  put_pod<uint64_t>(s, 0);  // no metadata
  put_pod<uint64_t>(s, before.empty() ? 1 : 2);
  s += before;
  put_pod<uint32_t>(s, static_cast<uint32_t>(name.size()));
  s += name;
  put_pod<uint8_t>(s, dtype);
  put_pod<uint8_t>(s, static_cast<uint8_t>(dims.size()));
  for (int64_t d : dims) put_pod<int64_t>(s, d);
  s.append(data_bytes, '\0');
  put_pod<uint64_t>(s, ag::checksum64(s.data(), s.size()));
  return s;
}
}  // namespace

TEST(FuzzRegressions, JsonNestingIsBoundedNotAStackOverflow) {
  // 100000 '[' recursed once per level and overflowed the stack.
  std::string deep(100000, '[');
  std::string e = test::error_text([&] { json::parse(deep, "deep.json"); });
  EXPECT_NE(e.find("deep.json:1:257"), std::string::npos) << e;
  EXPECT_NE(e.find("nested deeper than 256"), std::string::npos) << e;
  // 256 levels are still fine.
  std::string ok = std::string(256, '[') + std::string(256, ']');
  EXPECT_EQ(json::parse(ok).dump(-1), ok);
}

TEST(FuzzRegressions, JsonUnicodeEscapesAreStrict) {
  // "\uZZZZ" threw std::invalid_argument out of std::stoul (not a comac::Error), and "\u-001"
  // and "\u 12x" were read by stoul's lax rules.
  for (const char* bad : {R"("\uZZZZ")", R"("\u-001")", R"("\u 12x")", R"("\u12")", R"("\ud800")",
                          R"("\ud800\u0041")", R"("\udc00")"}) {
    std::string e = test::error_text([&] { json::parse(bad, "u.json"); });
    EXPECT_NE(e.find("u.json:1:"), std::string::npos) << bad << ": " << e;
  }
  // A surrogate pair is one code point: U+1F600 is F0 9F 98 80 in UTF-8; U+00E9 is C3 A9.
  EXPECT_EQ(json::parse(R"("\ud83d\ude00")").as_string(), "\xF0\x9F\x98\x80");
  EXPECT_EQ(json::parse(R"("\u00e9\u0041")").as_string(), "\xC3\xA9" "A");
}

TEST(FuzzRegressions, JsonNumbersFollowTheGrammar) {
  // strtod took "-nan", "-inf", hex and leading zeros: a NaN learning rate parsed as a number.
  for (const char* bad : {"-nan", "-inf", "-infinity", "0x10", "-0x1p3", "01", "1.", ".5", "-", "1e", "1e+",
                          "+1", "1e999", "-1e999"}) {
    std::string e = test::error_text([&] { json::parse(bad, "n.json"); });
    EXPECT_NE(e.find("n.json:1:"), std::string::npos) << bad << ": " << e;
  }
  EXPECT_EQ(json::parse("-0.5e-3").as_number(), -0.0005);
  EXPECT_EQ(json::parse("1E+2").as_number(), 100.0);
  EXPECT_EQ(json::parse("0").as_number(), 0.0);
  EXPECT_EQ(json::parse("[10,-20.25]")[1].as_number(), -20.25);
}

TEST(FuzzRegressions, PresetNumbersOutsideTheirFieldAreErrorsNotCasts) {
  // static_cast<float>(1e300) and static_cast<int64_t>(1e300) are undefined behaviour (UBSan
  // aborted), and levels = 2^32 + 1 wrapped to 1 through static_cast<int>.
  struct Case {
    const char* section;
    const char* key;
    json::Value value;
    const char* expect;
  };
  json::Value big_widths = json::Value::array();
  for (int i = 0; i < 4; ++i) big_widths.push_back(1e300);
  json::Value neg_crop = json::Value::array();
  neg_crop.push_back(240);
  neg_crop.push_back(-151);
  const Case cases[] = {
      {"net2d", "dropout", json::Value(1e300), "net2d: dropout 1e+300 outside [0, 0.99]"},
      {"net2d", "widths", big_widths, "net2d: widths has 1e+300, expected integers in [1, 4096]"},
      {"net3d", "levels", json::Value(int64_t{4294967297}), "net3d: levels 4294967297 outside [1, 16]"},
      {"net3d", "scale", json::Value(-1e39), "net3d: scale -1e+39 outside"},
      {"net3d", "m", json::Value(0.5), "expected an integer, got 0.5"},
      {"pretrain", "seed", json::Value(-1), "pretrain: seed -1 outside"},
      {"pretrain", "hflip", json::Value(1.5), "pretrain: hflip 1.5 outside [0, 1]"},
      {"pretrain", "crop", neg_crop, "pretrain: crop has -151, expected integers in [1, 16384]"},
      {"pretrain", "decay_at", [] {
         json::Value a = json::Value::array();
         a.push_back(2.0);
         return a;
       }(), "pretrain: decay_at has 2, outside [0, 1]"},
      {"", "target_frames_per_sequence", json::Value(-3), "target_frames_per_sequence -3 outside"},
  };
  for (const Case& c : cases) {
    json::Value doc = preset_with(c.section, c.key, c.value);
    std::string e = test::error_text([&] { models::parse_preset(doc, "p.json"); });
    EXPECT_NE(e.find("p.json"), std::string::npos) << c.key << ": " << e;
    EXPECT_NE(e.find(c.expect), std::string::npos) << c.key << ": " << e;
  }
}

TEST(FuzzRegressions, PresetFloatFieldsReadBackAfterWriting) {
  // dropout 0.99 is 0.99000001f as a float: a range check in double rejected the preset that
  // preset_to_json had just written.
  json::Value doc = preset_with("net2d", "dropout", json::Value(0.99));
  models::Preset p = models::parse_preset(doc, "p.json");
  models::Preset q = models::parse_preset(models::preset_to_json(p), "written");
  EXPECT_EQ(q.net2d.unet.dropout, 0.99f);
  EXPECT_TRUE(models::preset_differences(models::preset_to_json(p), models::preset_to_json(q)).empty());
}

TEST(FuzzRegressions, CheckpointShapeIsBoundedByTheBytesLeft) {
  // Dimensions below 2^40 each passed, so [2^39, 2^39] overflowed the element count (UB) and
  // [2^30, 4] allocated 16 GB before noticing the file held 0 data bytes.
  std::string e = test::error_text([&] {
    ag::Checkpoint::parse(checkpoint_with_tensor("w", 0, {int64_t{1} << 39, int64_t{1} << 39}, 0), "ovf.ckpt");
  });
  EXPECT_NE(e.find("ovf.ckpt: tensor 'w'"), std::string::npos) << e;
  EXPECT_NE(e.find("bytes left"), std::string::npos) << e;
  e = test::error_text([&] { ag::Checkpoint::parse(checkpoint_with_tensor("w", 1, {int64_t{1} << 30, 4}, 16), "big.ckpt"); });
  EXPECT_NE(e.find("big.ckpt: tensor 'w'"), std::string::npos) << e;
  // A zero-sized dimension does not license huge others (views multiply partial products).
  e = test::error_text([&] { ag::Checkpoint::parse(checkpoint_with_tensor("z", 0, {0, int64_t{1} << 39, int64_t{1} << 39}, 0), "z.ckpt"); });
  EXPECT_NE(e.find("z.ckpt: tensor 'z' with size 549755813888 in dimension 2 is too large"), std::string::npos) << e;
  // The right sizes read: a [2, 3] float tensor with its 24 bytes, and an empty [0, 5] one.
  ag::Checkpoint ck = ag::Checkpoint::parse(checkpoint_with_tensor("w", 0, {2, 3}, 24), "ok.ckpt");
  EXPECT_EQ(ck.get("w").shape(), Shape({2, 3}));
  ag::Checkpoint empty = ag::Checkpoint::parse(checkpoint_with_tensor("e", 1, {0, 5000}, 0), "ok.ckpt");
  EXPECT_EQ(empty.get_long("e").shape(), Shape({0, 5000}));  // no data bytes needed
}

TEST(FuzzRegressions, CheckpointNamesAndKeysAppearOnce) {
  // A second record under the same name was kept silently (get() returned the first).
  std::string first;
  put_pod<uint32_t>(first, 1);
  first += "w";
  put_pod<uint8_t>(first, 0);
  put_pod<uint8_t>(first, 1);
  put_pod<int64_t>(first, 1);
  first.append(4, '\0');
  std::string e = test::error_text([&] { ag::Checkpoint::parse(checkpoint_with_tensor("w", 1, {1}, 8, first), "dup.ckpt"); });
  EXPECT_NE(e.find("dup.ckpt: tensor 'w' appears twice"), std::string::npos) << e;
  // Metadata keys likewise (the second overwrote the first).
  std::string s = "COMACCKP";
  put_pod<uint32_t>(s, 1);
  put_pod<uint32_t>(s, 0);
  put_pod<uint64_t>(s, 2);
  for (const char* v : {"a", "b"}) {
    put_pod<uint32_t>(s, 3);
    s += "key";
    put_pod<uint64_t>(s, 1);
    s += v;
  }
  put_pod<uint64_t>(s, 0);
  put_pod<uint64_t>(s, ag::checksum64(s.data(), s.size()));
  e = test::error_text([&] { ag::Checkpoint::parse(s, "meta.ckpt"); });
  EXPECT_NE(e.find("meta.ckpt: metadata key 'key' appears twice"), std::string::npos) << e;
}

TEST(FuzzRegressions, CheckpointParseMatchesLoad) {
  // parse() on a file's bytes is what load() does: the same tensors and metadata.
  const std::string dir = test::temp_dir("fuzz-ckpt");
  ag::Checkpoint ck;
  Tensor w = Tensor::empty({3});
  for (int i = 0; i < 3; ++i) w[i] = 1.5f * i;
  ck.put("w", w);
  ck.set_meta("k", "v");
  ck.save(dir + "/c.ckpt");
  std::vector<unsigned char> b = read_file_bytes(dir + "/c.ckpt", "test");
  ag::Checkpoint a = ag::Checkpoint::parse(std::string(b.begin(), b.end()), "mem");
  ag::Checkpoint l = ag::Checkpoint::load(dir + "/c.ckpt");
  EXPECT_TRUE(test::bitwise_equal(a.get("w"), l.get("w")));
  EXPECT_EQ(a.meta("k"), "v");
  fs::remove_all(dir);
}
