#include "comac/data/stream_config.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <map>
#include <sstream>

#include "tensor/error.h"
#include "tensor/file_io.h"

namespace comac::data {

namespace {

std::vector<std::string> split_words(const std::string& line) {
  std::vector<std::string> w;
  std::istringstream in(line);
  std::string t;
  while (in >> t) w.push_back(t);
  return w;
}

int64_t parse_int(const std::string& v, const std::string& where, const std::string& key) {
  char* end = nullptr;
  errno = 0;
  long long x = std::strtoll(v.c_str(), &end, 10);
  COMAC_CHECK(!v.empty() && *end == 0 && errno == 0, where, ": ", key, "=", v, " is not an integer");
  return x;
}

// The same inside [lo, hi], checked before any narrowing cast (an int field must not wrap).
int64_t parse_int_in(const std::string& v, const std::string& where, const std::string& key, int64_t lo, int64_t hi) {
  int64_t x = parse_int(v, where, key);
  COMAC_CHECK(x >= lo && x <= hi, where, ": ", key, "=", v, " is outside ", lo, "..", hi);
  return x;
}

float parse_float(const std::string& v, const std::string& where, const std::string& key) {
  char* end = nullptr;
  errno = 0;
  float x = std::strtof(v.c_str(), &end);
  COMAC_CHECK(!v.empty() && *end == 0 && errno == 0 && std::isfinite(x), where, ": ", key, "=", v,
              " is not a number");
  return x;
}

void set_key(SequenceSpec& s, const std::string& key, const std::string& v, const std::string& where) {
  if (key == "seed") {
    int64_t x = parse_int(v, where, key);
    COMAC_CHECK(x >= 0, where, ": seed must be >= 0");
    s.seed = static_cast<uint64_t>(x);
  } else if (key == "frames") {
    s.frames = parse_int(v, where, key);
    COMAC_CHECK(s.frames >= 1, where, ": frames must be >= 1");
  } else if (key == "part") {
    size_t slash = v.find('/');
    COMAC_CHECK(slash != std::string::npos, where, ": part=", v, " must be k/n");
    s.part = static_cast<int>(parse_int_in(v.substr(0, slash), where, key, 1, 1 << 20));
    s.parts = static_cast<int>(parse_int_in(v.substr(slash + 1), where, key, 1, 1 << 20));
    COMAC_CHECK(s.parts >= 1 && s.part >= 1 && s.part <= s.parts, where, ": part=", v, " needs 1 <= k <= n");
  } else if (key == "conditions") {
    s.conditions = v;
  } else if (key == "style") {
    s.style = v;
  } else if (key == "lidar") {
    s.lidar = v;
  } else if (key == "camera") {
    s.camera = v;
  } else if (key == "step") {
    s.step = parse_float(v, where, key);
    COMAC_CHECK(s.step > 0 && s.step <= 10, where, ": step must be in (0, 10] metres");
  } else if (key == "path") {
    s.path = v;
  } else if (key == "lidar_beams") {
    s.lidar_beams = static_cast<int>(parse_int_in(v, where, key, 2, 256));
  } else if (key == "lidar_top" || key == "lidar_bottom") {
    float deg = parse_float(v, where, key);
    COMAC_CHECK(deg > -90 && deg < 90, where, ": ", key, " must be in (-90, 90) degrees");
    (key == "lidar_top" ? s.lidar_top : s.lidar_bottom) = deg;
  } else if (key == "lidar_step" || key == "lidar_height" || key == "lidar_range") {
    float x = parse_float(v, where, key);
    COMAC_CHECK(x > 0 && x <= 1000, where, ": ", key, " must be in (0, 1000]");
    (key == "lidar_step" ? s.lidar_step : key == "lidar_height" ? s.lidar_height : s.lidar_range) = x;
  } else {
    throw Error(str(where, ": unknown key '", key,
                    "' (known: seed, frames, part, conditions, style, lidar, camera, step, path, lidar_beams, "
                    "lidar_top, lidar_bottom, lidar_step, lidar_height, lidar_range)"));
  }
}

}  // namespace

StreamConfig parse_stream_config(const std::string& text, const std::string& origin) {
  StreamConfig c;
  c.origin = origin;
  SequenceSpec defaults;
  std::istringstream in(text);
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (auto h = line.find('#'); h != std::string::npos) line.resize(h);
    auto w = split_words(line);
    if (w.empty()) continue;
    const std::string where = str(origin, ":", lineno);
    const std::string& kw = w[0];
    auto key_values = [&](SequenceSpec& s, size_t from) {
      for (size_t i = from; i < w.size(); ++i) {
        size_t eq = w[i].find('=');
        COMAC_CHECK(eq != std::string::npos && eq > 0, where, ": expected key=value, got '", w[i], "'");
        set_key(s, w[i].substr(0, eq), w[i].substr(eq + 1), where);
      }
    };
    if (kw == "stream") {
      COMAC_CHECK(w.size() == 2, where, ": 'stream NAME'");
      c.name = w[1];
    } else if (kw == "classes") {
      COMAC_CHECK(w.size() == 2 && (w[1] == "s2s" || w[1] == "s2w"), where, ": 'classes s2s' or 'classes s2w'");
      c.classes = w[1];
    } else if (kw == "image") {
      COMAC_CHECK(w.size() == 2 && w[1].find('x') != std::string::npos, where, ": 'image WIDTHxHEIGHT'");
      size_t x = w[1].find('x');
      c.width = parse_int(w[1].substr(0, x), where, "width");
      c.height = parse_int(w[1].substr(x + 1), where, "height");
      COMAC_CHECK(c.width >= 16 && c.height >= 16 && c.width <= 8192 && c.height <= 8192, where,
                  ": image size outside 16..8192");
    } else if (kw == "default") {
      key_values(defaults, 1);
    } else if (kw == "sequence") {
      COMAC_CHECK(w.size() >= 2 && w[1].find('=') == std::string::npos, where, ": 'sequence NAME key=value ...'");
      SequenceSpec s = defaults;
      s.name = w[1];
      s.line = lineno;
      key_values(s, 2);
      for (auto& o : c.sequences)
        COMAC_CHECK(o.name != s.name, where, ": sequence ", s.name, " declared twice (first at line ", o.line, ")");
      c.sequences.push_back(s);
    } else {
      throw Error(str(where, ": unknown directive '", kw, "' (known: stream, classes, image, default, sequence)"));
    }
  }
  COMAC_CHECK(!c.sequences.empty(), origin, ": no sequence declared");
  if (c.name.empty()) c.name = origin;
  return c;
}

StreamConfig load_stream_config(const std::string& path) {
  return parse_stream_config(read_file(path, "stream config"), path);
}

namespace {
// The shortest text that reads back to the same float (the default 6 digits would not).
std::string float_text(float x) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}
}  // namespace

std::string to_text(const StreamConfig& c) {
  std::ostringstream o;
  o << "stream " << c.name << "\nclasses " << c.classes << "\nimage " << c.width << "x" << c.height << "\n";
  for (auto& s : c.sequences) {
    o << "sequence " << s.name << " seed=" << s.seed << " frames=" << s.frames;
    if (s.parts > 1) o << " part=" << s.part << "/" << s.parts;
    o << " conditions=" << s.conditions << " style=" << s.style << " lidar=" << s.lidar << " camera=" << s.camera
      << " step=" << float_text(s.step);
    if (!s.path.empty()) o << " path=" << s.path;
    if (s.lidar_beams) o << " lidar_beams=" << s.lidar_beams;
    if (!std::isnan(s.lidar_top)) o << " lidar_top=" << float_text(s.lidar_top);
    if (!std::isnan(s.lidar_bottom)) o << " lidar_bottom=" << float_text(s.lidar_bottom);
    if (s.lidar_step > 0) o << " lidar_step=" << float_text(s.lidar_step);
    if (s.lidar_height > 0) o << " lidar_height=" << float_text(s.lidar_height);
    if (s.lidar_range > 0) o << " lidar_range=" << float_text(s.lidar_range);
    o << "\n";
  }
  return o.str();
}

}  // namespace comac::data
