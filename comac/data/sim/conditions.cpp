#include "comac/data/sim/conditions.h"

#include <functional>

#include "tensor/error.h"

namespace comac::data::sim {

namespace {

struct Preset {
  const char* name;
  const char* help;
  std::function<void(Condition&)> apply;
};

void day(Condition& c) { c.light = Illumination{}; }

const std::vector<Preset>& presets() {
  static const std::vector<Preset> list = {
      {"day", "sun 45 deg high, clear sky", day},
      {"varied-sun", "day, sun azimuth/elevation drawn per sequence seed",
       [](Condition& c) {
         day(c);
         c.light.sun_jitter = 1;
       }},
      {"dawn", "sun 6 deg high to the side, pink-orange, dim",
       [](Condition& c) {
         day(c);
         Illumination& l = c.light;
         l.sun_elevation_deg = 6;
         l.sun_azimuth_deg = 100;
         l.sun_colour = {1.0f, 0.55f, 0.42f};
         l.sun_intensity = 1.5f;
         l.sky_zenith = {0.22f, 0.22f, 0.42f};
         l.sky_horizon = {0.85f, 0.55f, 0.50f};
         l.sky_intensity = 0.35f;
         l.exposure = 1.8f;
       }},
      {"sunset", "sun 4 deg high ahead, orange glare, dim",
       [](Condition& c) {
         day(c);
         Illumination& l = c.light;
         l.sun_elevation_deg = 4;
         l.sun_azimuth_deg = -12;
         l.sun_colour = {1.0f, 0.48f, 0.18f};
         l.sun_intensity = 2.0f;
         l.sky_zenith = {0.25f, 0.30f, 0.55f};
         l.sky_horizon = {1.0f, 0.52f, 0.22f};
         l.sky_intensity = 0.45f;
         l.exposure = 1.5f;
       }},
      {"night", "no sun; headlights, street lamps, lit windows; high gain",
       [](Condition& c) {
         day(c);
         Illumination& l = c.light;
         l.sun_intensity = 0;
         l.sky_zenith = {0.0008f, 0.0010f, 0.0025f};
         l.sky_horizon = {0.0030f, 0.0028f, 0.0035f};  // city glow
         l.sky_intensity = 1.0f;
         l.exposure = 1.8f;
         l.headlights = 36.0f;
         l.lamps = 9.0f;
         l.lit_windows = 0.3f;
         l.emissive = 1.0f;
         l.gain = 5.0f;
       }},
      {"clear", "no fog, no rain", [](Condition& c) { c.weather = Weather{}; }},
      {"overcast", "grey sky, diffuse light, no hard shadows",
       [](Condition& c) {
         c.weather = Weather{};
         c.weather.overcast = 0.75f;
       }},
      {"fog", "camera extinction 0.04/m, LiDAR attenuation and early returns",
       [](Condition& c) {
         c.weather = Weather{};
         c.weather.fog_density = 0.04f;
         c.weather.lidar_fog_density = 0.012f;
         c.weather.fog_early_return = 0.35f;
         c.weather.overcast = 0.8f;
       }},
      {"soft-rain", "light rain: streaks, wet ground; LiDAR drop-out and drop returns",
       [](Condition& c) {
         c.weather = Weather{};
         c.weather.rain = 0.35f;
         c.weather.wetness = 0.6f;
         c.weather.overcast = 0.7f;
         c.weather.fog_density = 0.006f;
       }},
      {"rain", "heavy rain: streaks, blur, dark wet ground; LiDAR drop-out and drop returns",
       [](Condition& c) {
         c.weather = Weather{};
         c.weather.rain = 0.85f;
         c.weather.wetness = 1.0f;
         c.weather.overcast = 0.95f;
         c.weather.fog_density = 0.012f;
       }},
      {"spring", "light green foliage with blossoms",
       [](Condition& c) {
         c.season = Season{};
         c.season.foliage_a = {0.22f, 0.45f, 0.08f};
         c.season.foliage_b = {0.35f, 0.55f, 0.12f};
         c.season.grass = {0.25f, 0.45f, 0.10f};
         c.season.blossom = 0.25f;
       }},
      {"summer", "dark green foliage", [](Condition& c) { c.season = Season{}; }},
      {"fall", "orange/red/yellow foliage, dry grass, fallen leaves",
       [](Condition& c) {
         c.season = Season{};
         c.season.foliage_a = {0.55f, 0.16f, 0.03f};
         c.season.foliage_b = {0.70f, 0.45f, 0.05f};
         c.season.grass = {0.32f, 0.28f, 0.10f};
         c.season.leaf_litter = 0.35f;
       }},
      {"winter", "bare trees, snow on ground and roofs",
       [](Condition& c) {
         c.season = Season{};
         c.season.foliage_a = {0.12f, 0.09f, 0.07f};
         c.season.foliage_b = {0.20f, 0.17f, 0.14f};
         c.season.grass = {0.75f, 0.77f, 0.80f};
         c.season.snow = 0.85f;
         c.season.bare_trees = true;
       }},
  };
  return list;
}

}  // namespace

const std::vector<std::pair<std::string, std::string>>& condition_presets() {
  static const std::vector<std::pair<std::string, std::string>> names = [] {
    std::vector<std::pair<std::string, std::string>> v;
    for (auto& p : presets()) v.emplace_back(p.name, p.help);
    return v;
  }();
  return names;
}

Condition make_condition(const std::string& spec) {
  Condition c;
  c.spec = spec.empty() ? "day" : spec;
  size_t start = 0;
  while (start <= spec.size() && !spec.empty()) {
    size_t plus = spec.find('+', start);
    std::string name = spec.substr(start, plus == std::string::npos ? std::string::npos : plus - start);
    const Preset* found = nullptr;
    for (auto& p : presets())
      if (name == p.name) found = &p;
    if (!found) {
      std::string known;
      for (auto& p : presets()) known += std::string(known.empty() ? "" : ", ") + p.name;
      throw Error(str("condition '", spec, "': unknown preset '", name, "' (known: ", known, ")"));
    }
    found->apply(c);
    if (plus == std::string::npos) break;
    start = plus + 1;
  }
  return c;
}

}  // namespace comac::data::sim
