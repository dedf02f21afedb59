// One field table per settings struct: each field's JSON name, its place in the struct, its
// range or choices and a line of help. Reading JSON (with the `--set` overrides already
// merged into it), writing it back, the validation messages and the `comac settings` help all
// derive from the table, and the default is the struct's own initialiser, so it lives once.
// Unknown keys are an error naming them (json::ConfigReader::finish).
#pragma once
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "comac/util/json.h"
#include "tensor/error.h"

namespace comac::settings {

// A closed or open interval of allowed values (integers use it too).
struct Range {
  double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;
  bool contains(double v) const {
    return std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  std::string text() const;  // "[0, 1]", "> 0", ">= 0", "any"
};
inline Range between(double lo, double hi) { return {lo, hi, false, false}; }
inline Range positive() { return {0, std::numeric_limits<double>::infinity(), true, false}; }
inline Range at_least(double lo) { return {lo, std::numeric_limits<double>::infinity(), false, false}; }
inline Range any_finite() { return {}; }

// The accessor of a member (nested ones too: COMAC_FIELD(contrastive.temperature)).
#define COMAC_FIELD(member) [](auto& s_) -> auto& { return s_.member; }

std::string format_number(double v);  // shortest text that reads back the same double

template <class S>
class Schema {
 public:
  struct Field {
    std::string name, range, help;
    std::function<void(S&, json::ConfigReader&)> read;  // reads and validates one key
    std::function<json::Value(const S&)> write;         // empty: an input-only key
  };

  explicit Schema(std::string what) : what_(std::move(what)) {}

  // `get` maps a settings struct to the field's storage, const or not (COMAC_FIELD(member):
  // a generic lambda), so nested members are fields too.
  template <class T, class Get>
  Schema& number(const char* name, Get get, Range r, const char* help) {
    static_assert(std::is_floating_point_v<T>);
    return add({name, r.text(), help,
                [=](S& s, json::ConfigReader& cr) {
                  T& f = get(s);
                  const double v = cr.number(name, static_cast<double>(f));
                  COMAC_CHECK(r.contains(v), cr.where(), ": ", name, " ", format_number(v), " outside ", r.text());
                  f = static_cast<T>(v);
                },
                [=](const S& s) { return json::Value(static_cast<double>(get(s))); }});
  }
  template <class Get>
  Schema& integer(const char* name, Get get, Range r, const char* help) {
    return add({name, r.text(), help,
                [=](S& s, json::ConfigReader& cr) {
                  int64_t& f = get(s);
                  const int64_t v = cr.integer(name, f);
                  COMAC_CHECK(r.contains(static_cast<double>(v)), cr.where(), ": ", name, " ", v, " outside ",
                              r.text());
                  f = v;
                },
                [=](const S& s) { return json::Value(get(s)); }});
  }
  template <class Get>
  Schema& boolean(const char* name, Get get, const char* help) {
    return add({name, "true | false", help,
                [=](S& s, json::ConfigReader& cr) { get(s) = cr.boolean(name, get(s)); },
                [=](const S& s) { return json::Value(get(s)); }});
  }
  template <class Get>
  Schema& numbers(const char* name, Get get, Range r, const char* help) {
    return add({name, r.text() == "any" ? std::string("list") : "list, each " + r.text(), help,
                [=](S& s, json::ConfigReader& cr) {
                  std::vector<double>& f = get(s);
                  f = cr.numbers(name, f);
                  for (double v : f)
                    COMAC_CHECK(r.contains(v), cr.where(), ": ", name, " has ", format_number(v), ", outside ",
                                r.text());
                },
                [=](const S& s) {
                  json::Value a = json::Value::array();
                  for (double v : get(s)) a.push_back(v);
                  return a;
                }});
  }
  // A string choice stored as T (an enum, a bool or the string itself): parsed once here.
  template <class T, class Get>
  Schema& choice(const char* name, Get get, std::vector<std::pair<std::string, T>> options, const char* help) {
    std::string names;
    for (auto& o : options) names += (names.empty() ? "" : " | ") + o.first;
    return add({name, names, help,
                [=](S& s, json::ConfigReader& cr) {
                  T& f = get(s);
                  const std::string v = cr.string(name, name_of(options, f));
                  for (auto& o : options)
                    if (o.first == v) {
                      f = o.second;
                      return;
                    }
                  throw Error(str(cr.where(), ": ", name, " '", v, "', expected ", names));
                },
                [=](const S& s) { return json::Value(name_of(options, get(s))); }});
  }
  // A key whose only allowed value is `value` (e.g. "params": "bn" for TENT): read, checked, written.
  Schema& constant(const char* name, std::string value, const char* help) {
    return add({name, value, help,
                [=](S&, json::ConfigReader& cr) {
                  const std::string v = cr.string(name, value);
                  COMAC_CHECK(v == value, cr.where(), ": ", name, " '", v, "', only '", value, "' is supported");
                },
                [=](const S&) { return json::Value(value); }});
  }
  // An input-only key (a shorthand that sets other fields, e.g. CoMAC's views_2d).
  Schema& shorthand(const char* name, const char* range, const char* help,
                    std::function<void(S&, json::ConfigReader&)> read) {
    return add({name, range, help, std::move(read), {}});
  }
  // Every field of `sub`, a schema of the struct that `get` reaches inside S.
  template <class T, class Get>
  Schema& include(const Schema<T>& sub, Get get) {
    for (const auto& f : sub.fields()) {
      auto rd = f.read;
      auto wr = f.write;
      add({f.name, f.range, f.help, [=](S& s, json::ConfigReader& cr) { rd(get(s), cr); },
           wr ? std::function<json::Value(const S&)>([=](const S& s) { return wr(get(s)); })
              : std::function<json::Value(const S&)>()});
    }
    for (const auto& c : sub.checks()) checks_.push_back([=](const S& s, const std::string& w) { c(get(s), w); });
    return *this;
  }
  // A rule over several fields, checked after every key was read.
  Schema& check(std::function<void(const S&, const std::string& where)> rule) {
    checks_.push_back(std::move(rule));
    return *this;
  }

  // `defaults` (the struct's initialiser unless a variant has its own) with the keys of `v`
  // read over it; `v` null: the defaults.
  S from_json(const json::Value& v, const std::string& where, S defaults = S{}) const {
    S s = std::move(defaults);
    if (!v.is_null()) {
      json::ConfigReader r(v, where);
      for (const Field& f : fields_) f.read(s, r);
      r.finish();
    }
    for (const auto& c : checks_) c(s, where);
    return s;
  }
  json::Value to_json(const S& s) const {
    json::Value v = json::Value::object();
    for (const Field& f : fields_)
      if (f.write) v[f.name] = f.write(s);
    return v;
  }
  // Markdown: key | default | allowed | meaning.
  std::string help(const S& defaults = S{}) const {
    std::string t = "| " + what_ + " | default | allowed | meaning |\n|---|---|---|---|\n";
    for (const Field& f : fields_)
      t += "| " + f.name + " | " + (f.write ? f.write(defaults).dump(-1) : std::string("-")) + " | " +
           escape_bars(f.range) + " | " + f.help + " |\n";
    return t;
  }
  const std::vector<Field>& fields() const { return fields_; }
  const std::vector<std::function<void(const S&, const std::string&)>>& checks() const { return checks_; }
  const std::string& what() const { return what_; }

 private:
  static std::string escape_bars(const std::string& s) {  // a Markdown cell keeps its '|'
    std::string out;
    for (char c : s) out += c == '|' ? std::string("\\|") : std::string(1, c);
    return out;
  }
  template <class T>
  static std::string name_of(const std::vector<std::pair<std::string, T>>& options, const T& v) {
    for (auto& o : options)
      if (o.second == v) return o.first;
    return options.empty() ? std::string() : options.front().first;
  }
  Schema& add(Field f) {
    for (const Field& g : fields_) COMAC_CHECK(g.name != f.name, what_, " settings: key '", f.name, "' twice");
    fields_.push_back(std::move(f));
    return *this;
  }
  std::string what_;
  std::vector<Field> fields_;
  std::vector<std::function<void(const S&, const std::string&)>> checks_;
};

}  // namespace comac::settings
