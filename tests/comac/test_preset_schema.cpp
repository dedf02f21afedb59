// The preset's field table: each built-in preset's text (the reference) reads into the fields
// it names and writes back to the same values; a missing or misspelt section, a wrong count
// and a value its field cannot hold are errors naming the section and key; the help lists
// every nested key as section.key.
#include <gtest/gtest.h>

#include <functional>

#include "comac/models/preset.h"
#include "tests/support/error_text.h"

using namespace comac;

namespace {

// Every key of `text` (the built-in document) holds the same value in `written`; numbers are
// compared as the float or integer their field is, so 0.4 matches 0.400000006.
void expect_contains(const json::Value& text, const json::Value& written, const std::string& path) {
  if (text.is_object()) {
    ASSERT_TRUE(written.is_object()) << path;
    for (const auto& [k, v] : text.items()) {
      ASSERT_TRUE(written.has(k)) << path << "." << k;
      expect_contains(v, written.at(k), path + "." + k);
    }
  } else if (text.is_array() && !text.is_object()) {
    ASSERT_TRUE(written.is_array()) << path;
    ASSERT_EQ(text.size(), written.size()) << path;
    for (size_t i = 0; i < text.size(); ++i) expect_contains(text[i], written[i], path + "[" + std::to_string(i) + "]");
  } else if (text.is_number()) {
    ASSERT_TRUE(written.is_number()) << path;
    EXPECT_EQ(static_cast<float>(text.as_number()), static_cast<float>(written.as_number())) << path;
  } else {
    EXPECT_EQ(text.dump(-1), written.dump(-1)) << path;
  }
}

json::Value embedded_with(const std::function<void(json::Value&)>& edit) {
  json::Value doc = models::load_preset("embedded").source_json;
  edit(doc);
  return doc;
}

std::string error_parsing(const json::Value& doc) {
  return test::error_text([&] { models::parse_preset(doc, "p.json"); });
}

}  // namespace

TEST(PresetSchema, BuiltInTextsReadIntoTheirFieldsAndWriteBack) {
  for (const std::string& name : models::builtin_preset_names()) {
    const models::Preset p = models::load_preset(name);
    const json::Value written = models::preset_to_json(p);
    expect_contains(p.source_json, written, name);
    // A written preset reads back to the same document.
    EXPECT_EQ(models::preset_to_json(models::parse_preset(written, "written")).dump(-1), written.dump(-1)) << name;
  }
  // Hand-checked fields of the embedded text.
  const models::Preset e = models::load_preset("embedded");
  EXPECT_EQ(e.source_width, 620);
  EXPECT_EQ(e.target_height, 151);
  EXPECT_EQ(e.net2d.unet.widths, (std::vector<int64_t>{16, 32, 64, 128}));
  EXPECT_EQ(e.net3d.scn.levels, 5);
  EXPECT_EQ(e.net3d.scn.voxelize.scale, 10.0f);
  EXPECT_EQ(e.pretrain.crop_w, 240);
  EXPECT_EQ(e.pretrain.seed, 1u);
  EXPECT_EQ(e.task_memory_mb, 1024);
  EXPECT_EQ(e.net2d.classes, 11);
}

TEST(PresetSchema, OptionalTaskTakesTheDefaultsRequiredSectionsDoNot) {
  json::Value no_task = embedded_with([](json::Value& d) {
    json::Value copy = json::Value::object();
    for (const auto& [k, v] : d.items())
      if (k != "task") copy[k] = v;
    d = copy;
  });
  const models::Preset p = models::parse_preset(no_task, "p.json");
  EXPECT_EQ(p.task_threads, models::Preset{}.task_threads);
  EXPECT_EQ(p.task_memory_mb, models::Preset{}.task_memory_mb);

  json::Value no_net3d = embedded_with([](json::Value& d) {
    json::Value copy = json::Value::object();
    for (const auto& [k, v] : d.items())
      if (k != "net3d") copy[k] = v;
    d = copy;
  });
  EXPECT_NE(error_parsing(no_net3d).find("net3d"), std::string::npos) << error_parsing(no_net3d);
}

TEST(PresetSchema, ErrorsNameTheSectionAndTheKey) {
  struct Case {
    std::function<void(json::Value&)> edit;
    const char* expect;
  };
  auto ints = [](std::vector<double> xs) {
    json::Value a = json::Value::array();
    for (double x : xs) a.push_back(x);
    return a;
  };
  const Case cases[] = {
      {[](json::Value& d) { d["net3d"]["mm"] = 8; }, "p.json: net3d: unknown key 'mm'"},
      {[&](json::Value& d) { d["net2d"]["widths"] = ints({16, 32, 64}); }, "net2d: widths has 3 entries, expected 4"},
      {[&](json::Value& d) { d["source_camera"] = ints({620}); }, "source_camera must be [width, height]"},
      {[&](json::Value& d) { d["pretrain"]["crop"] = ints({240, 1.5}); }, "pretrain: crop has 1.5"},
      {[](json::Value& d) { d["classes"] = "s2x"; }, "classes 's2x', expected s2s | s2w"},
      {[](json::Value& d) { d["pretrain"]["seed"] = 1e16; }, "pretrain: key 'seed'"},
      {[](json::Value& d) { d["task"]["threads"] = 0; }, "task: threads 0 outside [1, 4096]"},
      {[](json::Value& d) { d["adapt"] = 3; }, "adapt must be an object"},
      {[](json::Value& d) { d["name"] = json::Value(); }, "name"},
  };
  for (const Case& c : cases) {
    const std::string e = error_parsing(embedded_with(c.edit));
    EXPECT_NE(e.find(c.expect), std::string::npos) << c.expect << " | got: " << e;
  }
}

TEST(PresetSchema, HelpListsEveryNestedKeyWithThePresetsValue) {
  const models::Preset p = models::load_preset("paper");
  const std::string help = models::preset_schema().help(p);
  const json::Value written = models::preset_to_json(p);
  for (const auto& [k, v] : written.items()) {
    if (v.is_object() && k != "adapt") {
      for (const auto& [k2, v2] : v.items())
        EXPECT_NE(help.find("| " + k + "." + k2 + " | " + v2.dump(-1) + " |"), std::string::npos) << k << "." << k2;
    } else {
      EXPECT_NE(help.find("| " + k + " | "), std::string::npos) << k;
    }
  }
}

TEST(PresetSchema, AnotherClassSetNamesThePresetAfterIt) {
  const models::Preset e = models::load_preset("embedded");
  const models::Preset w = models::preset_for_classes(e, "s2w");
  EXPECT_EQ(w.name, "embedded-s2w");
  EXPECT_EQ(w.classes, "s2w");
  EXPECT_EQ(w.net2d.unet.widths, e.net2d.unet.widths);
  EXPECT_EQ(w.pretrain.iterations, e.pretrain.iterations);
  // Its own class set leaves the preset as it is.
  EXPECT_EQ(models::preset_for_classes(e, "s2s").name, "embedded");
  const std::string err = test::error_text([&] { models::preset_for_classes(e, "kitti"); });
  EXPECT_NE(err.find("class set 'kitti'"), std::string::npos) << err;
  EXPECT_NE(err.find("preset 'embedded'"), std::string::npos) << err;
}
