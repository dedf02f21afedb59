// Conditions: the target domains, as parameters of the renderer and the LiDAR. A condition is
// composed from named presets joined by '+', e.g. "winter+night" or "night+rain". Each preset
// sets one group of fields (illumination, weather or season), so composition across groups
// does not depend on the order; within a group the later preset wins.
//
//   preset      group         what it does
//   day         illumination  sun 45 deg high, clear blue sky (the default)
//   varied-sun  illumination  day with the sun's azimuth and elevation drawn per sequence seed
//   dawn        illumination  sun 6 deg high to the side, pink-orange, dim, long shadows
//   sunset      illumination  sun 4 deg high ahead (glare), orange, dim
//   night       illumination  no sun, dark sky, ego headlights, street lamps, lit windows,
//                             high camera gain (strong sensor noise)
//   overcast    weather       grey sky, sun mostly diffuse (soft, faint shadows)
//   fog         weather       camera extinction 0.04/m towards a grey fog colour, overcast;
//                             LiDAR two-way extinction 0.012/m and early (backscatter) returns
//   soft-rain   weather       overcast, wet ground, light streaks and blur; LiDAR drop-out and
//                             raindrop returns
//   rain        weather       heavy version of soft-rain
//   clear       weather       no fog, no rain (the default)
//   spring      season        light green foliage with blossoms, fresh grass
//   summer      season        dark green foliage, green grass (the default)
//   fall        season        orange / red / yellow foliage, dry grass, leaves on the ground
//   winter      season        bare grey-brown trees, snow on the ground, roofs and up-facing surfaces
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "comac/data/sim/vec.h"

namespace comac::data::sim {

struct Illumination {
  float sun_elevation_deg = 45;  // above the horizon
  float sun_azimuth_deg = 35;    // from the driving direction (+x) towards the left (+y)
  float sun_jitter = 0;          // > 0: azimuth drawn over +-180 deg and elevation over 25..65 deg per seed
  Vec3 sun_colour{1.0f, 0.96f, 0.90f};
  float sun_intensity = 3.2f;    // irradiance of a surface facing the sun
  Vec3 sky_zenith{0.20f, 0.38f, 0.80f};   // sky radiance straight up
  Vec3 sky_horizon{0.62f, 0.72f, 0.88f};  // and at the horizon
  float sky_intensity = 1.0f;    // scales the sky (ambient light and background)
  float exposure = 1.0f;         // camera exposure (auto-exposure target of the condition)
  float headlights = 0;          // ego headlight intensity (0 = off)
  float lamps = 0;               // street lamp intensity (0 = off)
  float lit_windows = 0;         // fraction of windows lit from inside
  float emissive = 0.3f;         // brightness of traffic-light and car lamps
  float gain = 1.0f;             // camera analogue gain: multiplies the sensor noise
};

struct Weather {
  float fog_density = 0;          // camera extinction (1/m): transmittance exp(-density * distance)
  Vec3 fog_tint{0.78f, 0.80f, 0.84f};  // fog colour relative to the horizon sky
  float lidar_fog_density = 0;    // LiDAR extinction (1/m): a return survives with exp(-2 density range)
  float fog_early_return = 0;     // probability that a lost return reports backscatter from the fog
  float rain = 0;                 // 0..1: camera streaks and blur; LiDAR drop-out and raindrop points
  float wetness = 0;              // 0..1: darker ground that mirrors the sky
  float overcast = 0;             // 0..1: sun turned into diffuse light, grey sky
};

struct Season {
  Vec3 foliage_a = {0.10f, 0.26f, 0.06f}, foliage_b = {0.16f, 0.33f, 0.08f};  // leaf colours
  Vec3 grass = {0.16f, 0.30f, 0.08f};
  float blossom = 0;      // fraction of canopy covered by white-pink blossoms
  float leaf_litter = 0;  // fallen leaves on ground surfaces
  float snow = 0;         // 0..1 snow cover of up-facing surfaces
  bool bare_trees = false;  // thinner canopies (winter)
};

struct Condition {
  std::string spec = "day";  // what it was made from
  Illumination light;
  Weather weather;
  Season season;
  float camera_noise = 0.008f;  // camera sensor noise (std, on [0, 1] values) at gain 1
  float lidar_range_noise = 0.02f;      // m (std)
  float lidar_intensity_noise = 0.03f;  // std
  float lidar_dropout = 0.0f;           // base probability that a return is lost
};

// Parses "a+b+c" (presets above); an unknown name is a comac::Error listing the known ones.
Condition make_condition(const std::string& spec);
// Names of all presets, and one line of help for each.
const std::vector<std::pair<std::string, std::string>>& condition_presets();

}  // namespace comac::data::sim
