// Part: what a simulated primitive is made of. Every triangle of a scene points at one Part:
// its fine class (hence its label in both benchmarks), its procedural texture, colours and
// LiDAR reflectivity.
#pragma once
#include <cstdint>

#include "comac/data/classes.h"
#include "comac/data/sim/vec.h"

namespace comac::data::sim {

enum class Texture : uint8_t {
  Plain,         // albedo, with mild noise
  Asphalt,       // grainy grey, patches
  Marking,       // paint
  Paving,        // sidewalk slabs (p0 = slab size)
  Concrete,      // curbs, bases
  Facade,        // walls with a window grid: p0 window spacing, p1 floor height, p2 window width, p3 window height
  Roof,          // tiles / tar
  Grass,         // terrain
  Leaves,        // canopies and bushes: albedo, albedo2 = second leaf colour
  Bark,          // trunks
  Metal,         // poles, frames
  SignFace,      // albedo ring, albedo2 inner
  CarPaint,      // body: albedo; lights at night (front / back faces)
  CarGlass,      // cabin: glass with pillars
  Rubber,        // wheels
  Cloth,         // persons: albedo top, albedo2 legs
  Skin,
  Wood,          // fence slats
  TrafficLight,  // housing with lamps
  Stripes,       // cones, barriers: albedo, albedo2 stripe
  LampHead,      // street light head: emissive at night
};

enum PartFlags : uint8_t {
  kSnowable = 1,   // collects snow on up-facing surfaces in winter
  kWettable = 2,   // darkens and reflects in rain
  kVegetation = 4, // takes the season's foliage colour
};

struct Part {
  FineClass fine = FineClass::Sky;
  Texture texture = Texture::Plain;
  uint8_t flags = 0;
  Vec3 albedo{0.5f, 0.5f, 0.5f};   // linear RGB
  Vec3 albedo2{0.2f, 0.2f, 0.2f};  // second colour, texture-specific
  float reflectivity = 0.3f;       // LiDAR reflectivity in [0, 1]
  float p[4] = {0, 0, 0, 0};       // texture parameters (see Texture)
  Vec3 origin{};                   // texture frame origin (e.g. a building's corner)
  float yaw = 0;                   // texture frame rotation about z (cars, signs)
  uint32_t seed = 0;               // per-object variation
};

// sRGB (0-255) to linear albedo.
inline Vec3 srgb(int r, int g, int b) {
  auto f = [](int v) {
    float c = v / 255.0f;
    return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
  };
  return {f(r), f(g), f(b)};
}

}  // namespace comac::data::sim
