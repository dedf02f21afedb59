// The method factory: one line per method.
#include "comac/methods/comac/comac_method.h"
#include "comac/methods/method.h"
#include "comac/methods/source/source_method.h"

namespace comac::methods {

std::vector<std::string> method_names() { return {"source", "comac"}; }

std::unique_ptr<Method> make_method(const std::string& name, const models::SourceModel& source,
                                    const json::Value& settings, uint64_t seed) {
  if (name == "source") return std::make_unique<SourceMethod>(source, settings);
  if (name == "comac") return std::make_unique<ComacMethod>(source, ComacSettings::from_json(settings, "adapt.comac"), seed);
  std::string names;
  for (auto& n : method_names()) names += (names.empty() ? "" : ", ") + n;
  throw Error(str("unknown method '", name, "' (methods: ", names, ")"));
}

}  // namespace comac::methods
