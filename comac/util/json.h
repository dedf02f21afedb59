// A small JSON value, parser and writer for configs, results and checkpoint metadata.
// Parse errors name the source (file or "<string>") with line and column. Reading a config
// goes through ConfigReader, which turns a missing key, a wrong type and an unknown key into
// a comac::Error naming the key and the file.
#pragma once
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace comac::json {

class Value {
 public:
  enum class Type { Null, Bool, Number, String, Array, Object };
  Value() = default;
  Value(bool b) : type_(Type::Bool), b_(b) {}
  Value(double d) : type_(Type::Number), d_(d) {}
  Value(int v) : type_(Type::Number), d_(v) {}
  Value(int64_t v) : type_(Type::Number), d_(static_cast<double>(v)) {}
  Value(const char* s) : type_(Type::String), s_(s) {}
  Value(std::string s) : type_(Type::String), s_(std::move(s)) {}
  static Value array();
  static Value object();

  Type type() const { return type_; }
  bool is_null() const { return type_ == Type::Null; }
  bool is_number() const { return type_ == Type::Number; }
  bool is_string() const { return type_ == Type::String; }
  bool is_bool() const { return type_ == Type::Bool; }
  bool is_array() const { return type_ == Type::Array; }
  bool is_object() const { return type_ == Type::Object; }
  static const char* type_name(Type t);

  // Typed access; a wrong type is a comac::Error naming `what`.
  double as_number(const std::string& what = "value") const;
  int64_t as_int(const std::string& what = "value") const;  // must be integral
  bool as_bool(const std::string& what = "value") const;
  const std::string& as_string(const std::string& what = "value") const;
  const std::vector<Value>& as_array(const std::string& what = "value") const;

  // Arrays
  void push_back(Value v);
  size_t size() const;
  const Value& operator[](size_t i) const;
  // Objects (keys keep insertion order for readable output)
  bool has(const std::string& key) const;
  const Value& at(const std::string& key) const;  // error if absent
  Value& operator[](const std::string& key);       // inserts null if absent
  const std::vector<std::pair<std::string, Value>>& items() const;

  std::string dump(int indent = 2) const;  // pretty by default; indent < 0: one line

 private:
  void dump_to(std::string& out, int indent, int depth) const;
  Type type_ = Type::Null;
  bool b_ = false;
  double d_ = 0.0;
  std::string s_;
  std::vector<Value> arr_;
  std::vector<std::pair<std::string, Value>> obj_;
};

Value parse(const std::string& text, const std::string& source = "<string>");
Value parse_file(const std::string& path);
void write_file(const std::string& path, const Value& v);  // atomic

// Reads an object as a config section: every get marks its key as used, and finish() throws
// if the object held a key nobody asked for (a typo in a config is an error, not a default).
class ConfigReader {
 public:
  ConfigReader(const Value& obj, std::string where);
  bool has(const std::string& key) const;
  double number(const std::string& key, double fallback);
  int64_t integer(const std::string& key, int64_t fallback);
  bool boolean(const std::string& key, bool fallback);
  std::string string(const std::string& key, const std::string& fallback);
  std::vector<double> numbers(const std::string& key, const std::vector<double>& fallback);
  std::vector<std::string> strings(const std::string& key, const std::vector<std::string>& fallback);
  // Required variants (missing key -> error naming it).
  double number(const std::string& key);
  int64_t integer(const std::string& key);
  std::string string(const std::string& key);
  const Value& value(const std::string& key);  // required
  ConfigReader section(const std::string& key);  // a nested object (required)
  void finish() const;
  const std::string& where() const { return where_; }

 private:
  std::string name(const std::string& key) const;
  const Value* obj_;
  std::string where_;
  std::shared_ptr<std::vector<std::string>> used_;
};

}  // namespace comac::json
