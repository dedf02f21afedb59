// The method factory: one line per method.
#include "comac/methods/comac/comac_method.h"
#include "comac/methods/cotta/cotta_method.h"
#include "comac/methods/eata/eata_method.h"
#include "comac/methods/lame/lame_method.h"
#include "comac/methods/method.h"
#include "comac/methods/mmtta/mmtta_method.h"
#include "comac/methods/pslabel/pslabel_method.h"
#include "comac/methods/source/source_method.h"
#include "comac/methods/tent/tent_method.h"
#include "comac/methods/xmuda_pl/xmuda_pl_method.h"

namespace comac::methods {

std::vector<std::string> method_names() {
  return {"source", "pslabel", "tent", "lame", "xmuda_pl", "mmtta", "mmtta_rs", "cotta", "eata", "eta", "comac"};
}

std::string method_settings_help(const std::string& name) {
  if (name == "source") return "";
  if (name == "pslabel") return PslabelSettings::schema().help();
  if (name == "tent") return TentSettings::schema().help();
  if (name == "lame") return LameSettings::schema().help();
  if (name == "xmuda_pl") return XmudaPlSettings::schema().help();
  if (name == "mmtta") return MmttaSettings::schema().help();
  if (name == "mmtta_rs") return MmttaSettings::schema().help({.restore = 0.01});
  if (name == "cotta") return CottaSettings::schema().help();
  if (name == "eata") return EataSettings::schema().help();
  if (name == "eta") return EataSettings::schema().help({.fisher = false});
  if (name == "comac") return ComacSettings::schema().help();
  throw Error(str("unknown method '", name, "'"));
}

std::unique_ptr<Method> make_method(const std::string& name, const models::SourceModel& source,
                                    const json::Value& settings, uint64_t seed) {
  const std::string where = "adapt." + name;
  if (name == "source") return std::make_unique<SourceMethod>(source, settings);
  if (name == "pslabel") return std::make_unique<PslabelMethod>(source, PslabelSettings::from_json(settings, where));
  if (name == "tent") return std::make_unique<TentMethod>(source, TentSettings::from_json(settings, where));
  if (name == "lame") return std::make_unique<LameMethod>(source, LameSettings::from_json(settings, where));
  if (name == "xmuda_pl") return std::make_unique<XmudaPlMethod>(source, XmudaPlSettings::from_json(settings, where), seed);
  if (name == "mmtta") return std::make_unique<MmttaMethod>(source, MmttaSettings::from_json(settings, where, {}), seed);
  if (name == "mmtta_rs") return std::make_unique<MmttaMethod>(source, MmttaSettings::from_json(settings, where, {.restore = 0.01}), seed, name);
  if (name == "cotta") return std::make_unique<CottaMethod>(source, CottaSettings::from_json(settings, where), seed);
  if (name == "eata") return std::make_unique<EataMethod>(source, EataSettings::from_json(settings, where, {}), name);
  if (name == "eta") return std::make_unique<EataMethod>(source, EataSettings::from_json(settings, where, {.fisher = false}), name);
  if (name == "comac") return std::make_unique<ComacMethod>(source, ComacSettings::from_json(settings, where), seed);
  std::string names;
  for (auto& n : method_names()) names += (names.empty() ? "" : ", ") + n;
  throw Error(str("unknown method '", name, "' (methods: ", names, ")"));
}

}  // namespace comac::methods
