// The method factory: one line per method, in method_names() order.
#include <mutex>
#include <vector>

#include "comac/methods/comac/comac_method.h"
#include "comac/methods/cotta/cotta_method.h"
#include "comac/methods/eata/eata_method.h"
#include "comac/methods/latte/latte_method.h"
#include "comac/methods/method_registry.h"
#include "comac/methods/mmtta/mmtta_method.h"
#include "comac/methods/pslabel/pslabel_method.h"
#include "comac/methods/source/source_method.h"
#include "comac/methods/tent/tent_method.h"
#include "comac/methods/xmuda_pl/xmuda_pl_method.h"
#include "comac/util/settings_text.h"

namespace comac::methods {

namespace {

struct Entry {
  std::string name;
  MethodFactory factory;  // empty: provided by `library`, not registered yet
  std::string library;    // the library and register call that provide it, for the error
  std::string note;       // beyond the paper: what it is (then not in method_names(): Table 1 stays the paper's)
};

// A factory from a settings type and a constructor taking (source, settings, seed).
template <class Settings, class Make>
MethodFactory factory(Make make) {
  return {[make](const models::SourceModel& source, const json::Value& settings, const std::string& where,
                 uint64_t seed) { return make(source, Settings::from_json(settings, where), seed); },
          [] { return Settings::schema().help(); },
          [](const json::Value& settings, const std::string& where) { Settings::from_json(settings, where); }};
}

// The variants' own defaults: MMTTA-rs restores, ETA has no Fisher regulariser.
MmttaSettings mmtta_rs_defaults() {
  MmttaSettings d;
  d.restore = 0.01;
  return d;
}
EataSettings eta_defaults() {
  EataSettings d;
  d.fisher = false;
  return d;
}

std::vector<Entry> core_methods() {
  using Src = const models::SourceModel&;
  std::vector<Entry> e;
  auto add = [&e](std::string name, MethodFactory f) { e.push_back({std::move(name), std::move(f), ""}); };
  add("source", {[](Src source, const json::Value& settings, const std::string&, uint64_t) {
                   return std::unique_ptr<Method>(std::make_unique<SourceMethod>(source, settings));
                 },
                 [] { return std::string(); },
                 [](const json::Value& v, const std::string& where) { SourceSettings::schema().from_json(v, where); }});
  add("pslabel", factory<PslabelSettings>([](Src s, const PslabelSettings& c, uint64_t) {
        return std::unique_ptr<Method>(std::make_unique<PslabelMethod>(s, c));
      }));
  add("tent", factory<TentSettings>([](Src s, const TentSettings& c, uint64_t) {
        return std::unique_ptr<Method>(std::make_unique<TentMethod>(s, c));
      }));
  e.push_back({"lame", {}, "comac::lame (CHOLMOD): link it and call comac::methods::register_lame()"});
  add("xmuda_pl", factory<XmudaPlSettings>([](Src s, const XmudaPlSettings& c, uint64_t seed) {
        return std::unique_ptr<Method>(std::make_unique<XmudaPlMethod>(s, c, seed));
      }));
  add("mmtta",
      {[](Src s, const json::Value& v, const std::string& where, uint64_t seed) {
         return std::unique_ptr<Method>(std::make_unique<MmttaMethod>(s, MmttaSettings::from_json(v, where), seed));
       },
       [] { return MmttaSettings::schema().help(); },
       [](const json::Value& v, const std::string& where) { MmttaSettings::from_json(v, where); }});
  add("mmtta_rs", {[](Src s, const json::Value& v, const std::string& where, uint64_t seed) {
                     return std::unique_ptr<Method>(std::make_unique<MmttaMethod>(
                         s, MmttaSettings::from_json(v, where, mmtta_rs_defaults()), seed, "mmtta_rs"));
                   },
                   [] { return MmttaSettings::schema().help(mmtta_rs_defaults()); },
                   [](const json::Value& v, const std::string& where) {
                     MmttaSettings::from_json(v, where, mmtta_rs_defaults());
                   }});
  add("cotta", factory<CottaSettings>([](Src s, const CottaSettings& c, uint64_t seed) {
        return std::unique_ptr<Method>(std::make_unique<CottaMethod>(s, c, seed));
      }));
  add("eata",
      {[](Src s, const json::Value& v, const std::string& where, uint64_t) {
         return std::unique_ptr<Method>(std::make_unique<EataMethod>(s, EataSettings::from_json(v, where), "eata"));
       },
       [] { return EataSettings::schema().help(); },
       [](const json::Value& v, const std::string& where) { EataSettings::from_json(v, where); }});
  add("eta", {[](Src s, const json::Value& v, const std::string& where, uint64_t) {
                return std::unique_ptr<Method>(
                    std::make_unique<EataMethod>(s, EataSettings::from_json(v, where, eta_defaults()), "eta"));
              },
              [] { return EataSettings::schema().help(eta_defaults()); },
              [](const json::Value& v, const std::string& where) { EataSettings::from_json(v, where, eta_defaults()); }});
  add("comac", factory<ComacSettings>([](Src s, const ComacSettings& c, uint64_t seed) {
        return std::unique_ptr<Method>(std::make_unique<ComacMethod>(s, c, seed));
      }));
  e.push_back({"latte", factory<LatteSettings>([](Src s, const LatteSettings& c, uint64_t) {
                 return std::unique_ptr<Method>(std::make_unique<LatteMethod>(s, c));
               }),
               "", "Latte (ECCV 2024), the CoMAC authors' successor: ST voxels over a window of frames"});
  return e;
}

// The adaptation tiers by cost (issue 28; beyond the paper, but for `source` and `comac`
// themselves): data, not code. A tier runs its base method with the preset's settings of the
// base, these over them, and the preset's own section for the tier (--set <tier>.key) last.
struct Tier {
  const char* name;
  const char* base;
  const char* settings;  // JSON
  const char* what;
};
constexpr Tier kTiers[] = {
    {"bn", "source", R"({"norm": "batch"})", "the source model on each frame's BN statistics, no weight change"},
    {"comac-static", "comac", R"({"lr": 0})",
     "CoMAC's views, iMPA, xMPF and queues with no weight change (lr 0: forward only)"},
};

const Tier* find_tier(const std::string& name) {
  for (const Tier& t : kTiers)
    if (name == t.name) return &t;
  return nullptr;
}

// The base's preset section, the tier's settings over it, then the tier's own section.
json::Value tier_settings(const Tier& t, const json::Value& adapt, const json::Value& own) {
  json::Value s = adapt.is_object() && adapt.has(t.base) ? adapt.at(t.base) : json::Value::object();
  const json::Value preset = json::parse(t.settings);
  for (const json::Value* layer : {&preset, &own})
    if (layer->is_object())
      for (const auto& [k, v] : layer->items()) s[k] = v;
  return s;
}

std::unique_ptr<Method> make_tier(const Tier& t, const models::SourceModel& source, const json::Value& own,
                                  uint64_t seed) {
  const json::Value s = tier_settings(t, source.preset.adapt, own);
  const std::string where = std::string("adapt.") + t.name;
  if (std::string(t.base) == "source") return std::make_unique<SourceMethod>(source, s, t.name);
  return std::make_unique<ComacMethod>(source, ComacSettings::from_json(s, where), seed, t.name);
}

std::mutex g_mutex;
std::vector<Entry>& entries() {
  static std::vector<Entry> e = core_methods();
  return e;
}

// The registered factory of `name`; a comac::Error naming the library to link when it is
// known but not registered, or the methods there are when it is unknown.
const MethodFactory& find(const std::string& name) {
  for (const Entry& e : entries()) {
    if (e.name != name) continue;
    COMAC_CHECK(e.factory.make, "method '", name, "' is not in the libraries linked: it is in ", e.library);
    return e.factory;
  }
  std::vector<std::string> names;
  for (const Entry& e : entries())
    if (e.factory.make) names.push_back(e.name);
  std::vector<std::string> tiers, all = names;
  for (const Tier& t : kTiers) tiers.push_back(t.name), all.push_back(t.name);
  throw Error(str("unknown method '", name, "'", settings::did_you_mean(name, all), " (methods: ",
                  settings::joined(names), "; tiers, beyond the paper: ", settings::joined(tiers), ")"));
}

}  // namespace

void register_method(const std::string& name, MethodFactory f) {
  COMAC_CHECK(f.make && f.settings_help, "register_method('", name, "'): the factory is incomplete");
  std::lock_guard<std::mutex> lock(g_mutex);
  for (Entry& e : entries())
    if (e.name == name) {
      e.factory = std::move(f);
      return;
    }
  entries().push_back({name, std::move(f), ""});
}

std::vector<std::string> method_names() {
  std::lock_guard<std::mutex> lock(g_mutex);
  std::vector<std::string> names;
  for (const Entry& e : entries())
    if (e.factory.make && e.note.empty()) names.push_back(e.name);
  return names;
}

std::vector<std::string> beyond_paper_method_names() {
  std::lock_guard<std::mutex> lock(g_mutex);
  std::vector<std::string> names;
  for (const Entry& e : entries())
    if (e.factory.make && !e.note.empty()) names.push_back(e.name);
  return names;
}

std::vector<std::string> known_method_names() {
  std::lock_guard<std::mutex> lock(g_mutex);
  std::vector<std::string> names;
  for (const Entry& e : entries()) names.push_back(e.name);
  for (const Tier& t : kTiers) names.push_back(t.name);
  return names;
}

void check_method_settings(const std::string& name, const json::Value& settings) {
  if (const Tier* t = find_tier(name)) {  // its base's schema over the tier's preset and own keys
    const json::Value s = tier_settings(*t, json::Value(), settings);
    return check_method_settings(t->base, s);
  }
  MethodFactory f;
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    f = find(name);
  }
  if (f.check) f.check(settings, "adapt." + name);
}

std::vector<std::string> tier_names() {
  std::vector<std::string> names;
  for (const Tier& t : kTiers) names.push_back(t.name);
  return names;
}

std::string method_note(const std::string& name) {
  if (const Tier* t = find_tier(name)) return std::string("beyond the paper: ") + t->what;
  std::lock_guard<std::mutex> lock(g_mutex);
  for (const Entry& e : entries())
    if (e.name == name && !e.note.empty()) return "beyond the paper: " + e.note;
  return "";
}

std::string method_settings_help(const std::string& name) {
  if (const Tier* t = find_tier(name))
    return str(method_note(name), ". ", t->base, "'s settings, with ", t->settings, " over them:\n\n",
               method_settings_help(t->base));
  const std::string note = method_note(name);
  std::lock_guard<std::mutex> lock(g_mutex);
  return note.empty() ? find(name).settings_help() : note + ".\n\n" + find(name).settings_help();
}

std::unique_ptr<Method> make_method(const std::string& name, const models::SourceModel& source,
                                    const json::Value& settings, uint64_t seed) {
  if (const Tier* t = find_tier(name)) return make_tier(*t, source, settings, seed);
  MethodFactory f;
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    f = find(name);
  }
  return f.make(source, settings, "adapt." + name, seed);
}

}  // namespace comac::methods
