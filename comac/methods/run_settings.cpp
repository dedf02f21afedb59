#include "comac/methods/run_settings.h"

#include <algorithm>

#include "comac/methods/method.h"
#include "comac/util/settings_text.h"
#include "tensor/error.h"

namespace comac::methods {

namespace {

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

// Every section of `adapt` read against its method's schema; `source` prefixes the errors.
void check_sections(const json::Value& adapt, const std::vector<std::string>& methods, const std::string& source) {
  std::vector<std::string> linked = method_names();
  for (const std::string& m : beyond_paper_method_names()) linked.push_back(m);
  const std::vector<std::string> known = known_method_names();
  try {
    for (const std::string& m : methods)
      if (adapt.has(m)) check_method_settings(m, adapt.at(m));
    for (const auto& [name, section] : adapt.items()) {
      if (contains(methods, name)) continue;
      if (contains(linked, name) || contains(tier_names(), name))
        check_method_settings(name, section);
      else
        COMAC_CHECK(contains(known, name), "adapt: '", name, "' is not a method",
                    settings::did_you_mean(name, known), " (methods: ", settings::joined(known), ")");
    }
  } catch (const Error& e) {
    throw Error(source + ": " + e.what());
  }
}

}  // namespace

json::Value resolve_run_settings(const json::Value& preset_adapt, const std::string& text, const std::string& what,
                                 const std::vector<std::string>& methods, Prefixes prefixes) {
  for (const std::string& m : methods) check_method_settings(m, json::Value());  // the method exists
  json::Value adapt = preset_adapt.is_object() ? preset_adapt : json::Value::object();
  check_sections(adapt, methods, "the preset's adapt settings");
  const json::Value given = settings::parse_text(text, what);
  const std::vector<std::string> allowed = prefixes == Prefixes::AnyMethod ? known_method_names() : methods;
  const std::string quoted = what + " '" + text + "'";
  for (const auto& [name, section] : given.items()) {
    if (!contains(allowed, name))
      throw Error(str(quoted, ": unknown prefix '", name, "'", settings::did_you_mean(name, allowed),
                      prefixes == Prefixes::AnyMethod ? "; a key starts with a method: " : "; a key starts with the method run: ",
                      settings::joined(allowed), " (this run: ", settings::joined(methods), ", e.g. ",
                      methods.empty() ? std::string("comac") : methods.back(), ".<key>=<value>)"));
    COMAC_CHECK(section.is_object(), quoted, ": '", name, "' holds the method's keys (", name,
                ".<key>=<value>), not one value");
  }
  settings::merge(adapt, given);
  if (!given.items().empty()) check_sections(adapt, methods, quoted);
  return adapt;
}

}  // namespace comac::methods
