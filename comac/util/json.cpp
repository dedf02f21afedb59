#include "comac/util/json.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>

#include "tensor/error.h"
#include "tensor/file_io.h"

namespace comac::json {

Value Value::array() {
  Value v;
  v.type_ = Type::Array;
  return v;
}
Value Value::object() {
  Value v;
  v.type_ = Type::Object;
  return v;
}

const char* Value::type_name(Type t) {
  switch (t) {
    case Type::Null: return "null";
    case Type::Bool: return "a boolean";
    case Type::Number: return "a number";
    case Type::String: return "a string";
    case Type::Array: return "an array";
    case Type::Object: return "an object";
  }
  return "?";
}

double Value::as_number(const std::string& what) const {
  COMAC_CHECK(type_ == Type::Number, what, ": expected a number, got ", type_name(type_));
  return d_;
}
int64_t Value::as_int(const std::string& what) const {
  double d = as_number(what);
  COMAC_CHECK(std::floor(d) == d && std::fabs(d) < 9.0e15, what, ": expected an integer, got ", d);
  return static_cast<int64_t>(d);
}
bool Value::as_bool(const std::string& what) const {
  COMAC_CHECK(type_ == Type::Bool, what, ": expected true or false, got ", type_name(type_));
  return b_;
}
const std::string& Value::as_string(const std::string& what) const {
  COMAC_CHECK(type_ == Type::String, what, ": expected a string, got ", type_name(type_));
  return s_;
}
const std::vector<Value>& Value::as_array(const std::string& what) const {
  COMAC_CHECK(type_ == Type::Array, what, ": expected an array, got ", type_name(type_));
  return arr_;
}

void Value::push_back(Value v) {
  if (type_ == Type::Null) type_ = Type::Array;
  COMAC_CHECK(type_ == Type::Array, "json: push_back on ", type_name(type_));
  arr_.push_back(std::move(v));
}
size_t Value::size() const { return type_ == Type::Array ? arr_.size() : obj_.size(); }
const Value& Value::operator[](size_t i) const {
  COMAC_CHECK(type_ == Type::Array && i < arr_.size(), "json: index ", i, " of ", type_name(type_), " of size ",
              size());
  return arr_[i];
}
bool Value::has(const std::string& key) const {
  if (type_ != Type::Object) return false;
  for (auto& kv : obj_)
    if (kv.first == key) return true;
  return false;
}
const Value& Value::at(const std::string& key) const {
  COMAC_CHECK(type_ == Type::Object, "json: key '", key, "' looked up in ", type_name(type_));
  for (auto& kv : obj_)
    if (kv.first == key) return kv.second;
  throw Error(str("json: no key '", key, "'"));
}
Value& Value::operator[](const std::string& key) {
  if (type_ == Type::Null) type_ = Type::Object;
  COMAC_CHECK(type_ == Type::Object, "json: key '", key, "' set on ", type_name(type_));
  for (auto& kv : obj_)
    if (kv.first == key) return kv.second;
  obj_.push_back({key, Value()});
  return obj_.back().second;
}
const std::vector<std::pair<std::string, Value>>& Value::items() const { return obj_; }

namespace {
void escape(std::string& out, const std::string& s) {
  out += '"';
  for (unsigned char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += static_cast<char>(c);
        }
    }
  }
  out += '"';
}
}  // namespace

void Value::dump_to(std::string& out, int indent, int depth) const {
  auto newline = [&](int d) {
    if (indent < 0) return;
    out += '\n';
    out.append(static_cast<size_t>(indent * d), ' ');
  };
  switch (type_) {
    case Type::Null: out += "null"; break;
    case Type::Bool: out += b_ ? "true" : "false"; break;
    case Type::Number: {
      if (!std::isfinite(d_)) {
        out += "null";  // JSON has no NaN/Inf; writers of results check finiteness first
      } else if (std::floor(d_) == d_ && std::fabs(d_) < 1e15) {
        out += std::to_string(static_cast<int64_t>(d_));
      } else {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.9g", d_);
        out += buf;
      }
      break;
    }
    case Type::String: escape(out, s_); break;
    case Type::Array: {
      out += '[';
      bool simple = true;
      for (auto& v : arr_) simple &= !(v.is_array() || v.is_object());
      for (size_t i = 0; i < arr_.size(); ++i) {
        if (i) out += simple || indent < 0 ? ", " : ",";
        if (!simple) newline(depth + 1);
        arr_[i].dump_to(out, indent, depth + 1);
      }
      if (!simple && !arr_.empty()) newline(depth);
      out += ']';
      break;
    }
    case Type::Object: {
      out += '{';
      for (size_t i = 0; i < obj_.size(); ++i) {
        if (i) out += ',';
        newline(depth + 1);
        escape(out, obj_[i].first);
        out += indent < 0 ? ":" : ": ";
        obj_[i].second.dump_to(out, indent, depth + 1);
      }
      if (!obj_.empty()) newline(depth);
      out += '}';
      break;
    }
  }
}

std::string Value::dump(int indent) const {
  std::string out;
  dump_to(out, indent, 0);
  return out;
}

namespace {
class Parser {
 public:
  Parser(const std::string& t, const std::string& src) : t_(t), src_(src) {}
  Value document() {
    Value v = value();
    ws();
    if (i_ != t_.size()) fail("unexpected text after the JSON value");
    return v;
  }

 private:
  [[noreturn]] void fail(const std::string& msg) {
    size_t line = 1, col = 1;
    for (size_t j = 0; j < i_ && j < t_.size(); ++j) {
      if (t_[j] == '\n') {
        line++;
        col = 1;
      } else {
        col++;
      }
    }
    throw Error(str(src_, ":", line, ":", col, ": ", msg));
  }
  void ws() {
    while (i_ < t_.size()) {
      char c = t_[i_];
      if (c == ' ' || c == '\t' || c == '\n' || c == '\r') {
        i_++;
      } else if (c == '/' && i_ + 1 < t_.size() && t_[i_ + 1] == '/') {  // comments in configs
        while (i_ < t_.size() && t_[i_] != '\n') i_++;
      } else {
        break;
      }
    }
  }
  // Nesting deeper than this is an error, not a stack overflow (configs nest 3 or 4 deep).
  static constexpr int kMaxDepth = 256;
  struct DepthGuard {
    int& depth;
    explicit DepthGuard(int& d) : depth(d) { ++depth; }
    ~DepthGuard() { --depth; }
  };
  Value value() {
    ws();
    if (i_ >= t_.size()) fail("unexpected end of input");
    char c = t_[i_];
    if (c == '{' || c == '[') {
      DepthGuard guard(depth_);
      if (depth_ > kMaxDepth) fail(str("arrays and objects nested deeper than ", kMaxDepth));
      return c == '{' ? object() : arr();
    }
    if (c == '"') return Value(string());
    if (c == 't' && t_.compare(i_, 4, "true") == 0) {
      i_ += 4;
      return Value(true);
    }
    if (c == 'f' && t_.compare(i_, 5, "false") == 0) {
      i_ += 5;
      return Value(false);
    }
    if (c == 'n' && t_.compare(i_, 4, "null") == 0) {
      i_ += 4;
      return Value();
    }
    if (c == '-' || (c >= '0' && c <= '9')) return number();
    fail(str("unexpected character '", c, "'"));
  }
  bool digit_at(size_t j) const { return j < t_.size() && t_[j] >= '0' && t_[j] <= '9'; }
  // JSON's number grammar exactly: -?(0|[1-9][0-9]*)(.[0-9]+)?([eE][+-]?[0-9]+)? (strtod alone
  // would also take "-nan", "-inf", hex and leading zeros).
  Value number() {
    size_t j = i_;
    if (t_[j] == '-') j++;
    if (!digit_at(j)) fail("malformed number");
    if (t_[j] == '0') {
      j++;
    } else {
      while (digit_at(j)) j++;
    }
    if (j < t_.size() && t_[j] == '.') {
      j++;
      if (!digit_at(j)) fail("malformed number (no digit after the decimal point)");
      while (digit_at(j)) j++;
    }
    if (j < t_.size() && (t_[j] == 'e' || t_[j] == 'E')) {
      j++;
      if (j < t_.size() && (t_[j] == '+' || t_[j] == '-')) j++;
      if (!digit_at(j)) fail("malformed number (no digit in the exponent)");
      while (digit_at(j)) j++;
    }
    const std::string token = t_.substr(i_, j - i_);
    errno = 0;
    double d = std::strtod(token.c_str(), nullptr);
    if (errno == ERANGE || !std::isfinite(d)) fail(str("number ", token, " is out of range"));
    i_ = j;
    return Value(d);
  }
  unsigned hex4() {
    if (i_ + 4 > t_.size()) fail("short \\u escape");
    unsigned cp = 0;
    for (int k = 0; k < 4; ++k) {
      char h = t_[i_ + k];
      unsigned v = h >= '0' && h <= '9' ? h - '0' : h >= 'a' && h <= 'f' ? h - 'a' + 10 : h >= 'A' && h <= 'F' ? h - 'A' + 10 : 16u;
      if (v == 16u) fail("\\u escape needs 4 hex digits");
      cp = cp * 16 + v;
    }
    i_ += 4;
    return cp;
  }
  // One \uXXXX escape (after the 'u'), a surrogate pair taking two, appended as UTF-8.
  void unicode_escape(std::string& s) {
    unsigned cp = hex4();
    if (cp >= 0xDC00 && cp <= 0xDFFF) fail("\\u escape: a low surrogate without a high one");
    if (cp >= 0xD800 && cp <= 0xDBFF) {
      if (t_.compare(i_, 2, "\\u") != 0) fail("\\u escape: a high surrogate without a low one");
      i_ += 2;
      unsigned lo = hex4();
      if (lo < 0xDC00 || lo > 0xDFFF) fail("\\u escape: a high surrogate without a low one");
      cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
    }
    if (cp < 0x80) {
      s += static_cast<char>(cp);
    } else if (cp < 0x800) {
      s += static_cast<char>(0xC0 | (cp >> 6));
      s += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      s += static_cast<char>(0xE0 | (cp >> 12));
      s += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      s += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      s += static_cast<char>(0xF0 | (cp >> 18));
      s += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
      s += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      s += static_cast<char>(0x80 | (cp & 0x3F));
    }
  }
  std::string string() {
    i_++;  // opening quote
    std::string s;
    while (true) {
      if (i_ >= t_.size()) fail("unterminated string");
      char c = t_[i_++];
      if (c == '"') break;
      if (c == '\\') {
        if (i_ >= t_.size()) fail("unterminated escape");
        char e = t_[i_++];
        switch (e) {
          case '"': s += '"'; break;
          case '\\': s += '\\'; break;
          case '/': s += '/'; break;
          case 'n': s += '\n'; break;
          case 't': s += '\t'; break;
          case 'r': s += '\r'; break;
          case 'b': s += '\b'; break;
          case 'f': s += '\f'; break;
          case 'u': unicode_escape(s); break;
          default: fail(str("unknown escape \\", e));
        }
      } else {
        s += c;
      }
    }
    return s;
  }
  Value arr() {
    i_++;
    Value v = Value::array();
    ws();
    if (i_ < t_.size() && t_[i_] == ']') {
      i_++;
      return v;
    }
    while (true) {
      v.push_back(value());
      ws();
      if (i_ >= t_.size()) fail("unterminated array");
      if (t_[i_] == ',') {
        i_++;
        continue;
      }
      if (t_[i_] == ']') {
        i_++;
        return v;
      }
      fail("expected ',' or ']' in an array");
    }
  }
  Value object() {
    i_++;
    Value v = Value::object();
    ws();
    if (i_ < t_.size() && t_[i_] == '}') {
      i_++;
      return v;
    }
    while (true) {
      ws();
      if (i_ >= t_.size() || t_[i_] != '"') fail("expected a key string");
      std::string k = string();
      if (v.has(k)) fail(str("duplicate key '", k, "'"));
      ws();
      if (i_ >= t_.size() || t_[i_] != ':') fail("expected ':' after a key");
      i_++;
      v[k] = value();
      ws();
      if (i_ >= t_.size()) fail("unterminated object");
      if (t_[i_] == ',') {
        i_++;
        continue;
      }
      if (t_[i_] == '}') {
        i_++;
        return v;
      }
      fail("expected ',' or '}' in an object");
    }
  }
  const std::string& t_;
  const std::string& src_;
  size_t i_ = 0;
  int depth_ = 0;
};
}  // namespace

Value parse(const std::string& text, const std::string& source) { return Parser(text, source).document(); }

Value parse_file(const std::string& path) {
  return parse(comac::read_file(path, "JSON file"), path);
}

void write_file(const std::string& path, const Value& v) { comac::write_file_atomic(path, v.dump() + "\n"); }

ConfigReader::ConfigReader(const Value& obj, std::string where)
    : obj_(&obj), where_(std::move(where)), used_(std::make_shared<std::vector<std::string>>()) {
  COMAC_CHECK(obj.is_object(), where_, ": expected an object, got ", Value::type_name(obj.type()));
}

std::string ConfigReader::name(const std::string& key) const { return str(where_, ": key '", key, "'"); }

bool ConfigReader::has(const std::string& key) const { return obj_->has(key); }

const Value& ConfigReader::value(const std::string& key) {
  COMAC_CHECK(obj_->has(key), where_, ": missing key '", key, "'");
  used_->push_back(key);
  return obj_->at(key);
}

double ConfigReader::number(const std::string& key) { return value(key).as_number(name(key)); }
int64_t ConfigReader::integer(const std::string& key) { return value(key).as_int(name(key)); }
std::string ConfigReader::string(const std::string& key) { return value(key).as_string(name(key)); }

double ConfigReader::number(const std::string& key, double fallback) {
  return has(key) ? number(key) : fallback;
}
int64_t ConfigReader::integer(const std::string& key, int64_t fallback) {
  return has(key) ? integer(key) : fallback;
}
bool ConfigReader::boolean(const std::string& key, bool fallback) {
  return has(key) ? value(key).as_bool(name(key)) : fallback;
}
std::string ConfigReader::string(const std::string& key, const std::string& fallback) {
  return has(key) ? string(key) : fallback;
}
std::vector<double> ConfigReader::numbers(const std::string& key, const std::vector<double>& fallback) {
  if (!has(key)) return fallback;
  std::vector<double> out;
  const auto& arr = value(key).as_array(name(key));
  for (size_t i = 0; i < arr.size(); ++i) out.push_back(arr[i].as_number(str(name(key), "[", i, "]")));
  return out;
}
std::vector<std::string> ConfigReader::strings(const std::string& key, const std::vector<std::string>& fallback) {
  if (!has(key)) return fallback;
  std::vector<std::string> out;
  const auto& arr = value(key).as_array(name(key));
  for (size_t i = 0; i < arr.size(); ++i) out.push_back(arr[i].as_string(str(name(key), "[", i, "]")));
  return out;
}
ConfigReader ConfigReader::section(const std::string& key) {
  return ConfigReader(value(key), str(where_, ": ", key));
}

void ConfigReader::finish() const {
  for (auto& kv : obj_->items()) {
    bool used = false;
    for (auto& u : *used_) used |= u == kv.first;
    COMAC_CHECK(used, where_, ": unknown key '", kv.first, "'");
  }
}

}  // namespace comac::json
