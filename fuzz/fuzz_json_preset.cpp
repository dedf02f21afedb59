// The JSON parser and the strict config reader over it, through the preset parser: parse, dump
// and parse again, then models::parse_preset, whose written-back JSON must parse to the same
// preset.
#include <cstddef>
#include <cstdint>
#include <string>

#include "comac/models/preset.h"
#include "comac/util/json.h"
#include "tensor/error.h"

using namespace comac;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  json::Value doc;
  try {
    doc = json::parse(text, "fuzz.json");
  } catch (const Error&) {
    return 0;
  }
  // What the writer writes reads back, and after one round the text is a fixed point (numbers
  // are written with 9 significant digits, so the first round may round them).
  for (int indent : {2, -1}) {
    try {
      const std::string once = json::parse(doc.dump(indent), "dump").dump(indent);
      if (json::parse(once, "dump").dump(indent) != once) __builtin_trap();
    } catch (const Error&) {
      __builtin_trap();
    }
  }
  models::Preset p;
  try {
    p = models::parse_preset(doc, "fuzz.json");
  } catch (const Error&) {
    return 0;
  }
  // A parsed preset written back parses to the same preset.
  try {
    json::Value again = models::preset_to_json(p);
    models::Preset q = models::parse_preset(again, "written preset");
    if (!models::preset_differences(again, models::preset_to_json(q)).empty()) __builtin_trap();
    (void)models::preset_differences(doc, again);
  } catch (const Error&) {
    __builtin_trap();
  }
  return 0;
}
