#include "comac/models/adapt_settings.h"

#include "comac/models/preset.h"
#include "tensor/error.h"

namespace comac::models {

void apply_overrides(json::Value& root, const std::string& spec, const std::string& what) {
  size_t start = 0;
  while (start < spec.size()) {
    size_t end = spec.find(',', start);
    if (end == std::string::npos) end = spec.size();
    const std::string item = spec.substr(start, end - start);
    start = end + 1;
    if (item.empty()) continue;
    const size_t eq = item.find('=');
    COMAC_CHECK(eq != std::string::npos && eq > 0, what, ": '", item, "' is not key=value");
    const std::string key = item.substr(0, eq), val = item.substr(eq + 1);
    json::Value* node = &root;
    size_t p = 0;
    while (true) {
      const size_t dot = key.find('.', p);
      const std::string part = key.substr(p, dot == std::string::npos ? std::string::npos : dot - p);
      COMAC_CHECK(!part.empty(), what, ": empty part in key '", key, "'");
      if (!node->is_object()) *node = json::Value::object();
      node = &(*node)[part];
      if (dot == std::string::npos) break;
      p = dot + 1;
    }
    try {
      *node = json::parse(val, what + " " + key);
    } catch (const Error&) {
      *node = json::Value(val);
    }
  }
}

namespace {
void merge_into(json::Value& root, const json::Value& over) {
  for (const auto& [key, value] : over.items()) {
    json::Value& slot = root[key];
    if (slot.is_object() && value.is_object())
      merge_into(slot, value);
    else
      slot = value;
  }
}
}  // namespace

void apply_settings(json::Value& root, const std::string& text, const std::string& what) {
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos || text[first] != '{') return apply_overrides(root, text, what);
  const json::Value over = json::parse(text, what);
  if (!root.is_object()) root = json::Value::object();
  merge_into(root, over);
}

SourceModel load_source_for_adapt(const std::string& path) {
  SourceModel m = SourceModel::load(path);
  std::string base = m.preset.name;
  for (const char* suffix : {"-s2s", "-s2w"})
    if (base.size() > 4 && base.compare(base.size() - 4, 4, suffix) == 0) base.resize(base.size() - 4);
  for (const std::string& b : builtin_preset_names())
    if (b == base) m.preset.adapt = load_preset(b).adapt;
  if (!m.preset.adapt.is_object()) m.preset.adapt = json::Value::object();
  return m;
}

json::Value method_adapt_settings(const Preset& preset, const std::string& method) {
  return preset.adapt.is_object() && preset.adapt.has(method) ? preset.adapt.at(method) : json::Value();
}

}  // namespace comac::models
