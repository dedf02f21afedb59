// Shading of the simulated camera: procedural textures per Part (with the season's foliage,
// snow, wetness and fallen leaves), the sky, and the light model: sun with hard shadows from
// occlusion rays, sky ambient, ego headlights and street lamps at night, emissive lamps and lit
// windows, fog. Also the surface reflectivity the LiDAR sees (snow brightens, wetness darkens).
#pragma once
#include <cstdint>
#include <vector>

#include "comac/data/sim/conditions.h"
#include "comac/data/sim/scene.h"
#include "comac/data/sim/style.h"

namespace comac::data::sim {

struct Spot {  // a light source for one frame (headlight or lamp), in world coordinates
  Vec3 position, direction;  // direction: the beam axis (unit)
  Vec3 intensity;            // radiant intensity on the axis
  float cos_inner = -1, cos_outer = -2;  // spot cone (cosines); cos_outer < -1: omnidirectional
  float max_dist = 60;       // beyond this the light is ignored
};

// Per-frame constants of the light model.
struct Lighting {
  Vec3 sun_dir{0, 0, 1};  // towards the sun
  Vec3 sun{0, 0, 0};      // sun irradiance (after overcast)
  Vec3 sky_zenith, sky_horizon;  // sky radiance (after overcast)
  Vec3 fog_colour;
  float fog_density = 0;
  float exposure = 1;
  float emissive = 0;      // traffic lights, lamps
  float car_lights = 0;    // car head/tail lamps on (night)
  float lit_windows = 0;
  float lamp_glow = 0;     // emission of lamp heads
  std::vector<Spot> spots; // headlights and nearby lamps
  const Condition* condition = nullptr;
  const SceneStyle* style = nullptr;
};

// Builds the frame's lighting: the ego pose gives the headlights; lamps within range of the ego.
void make_lighting(Lighting& out, const Condition& cond, const SceneStyle& style, const Scene& scene,
                   const Vec3& ego_position, float ego_yaw, uint64_t sequence_seed);

// Sky radiance seen along a unit direction.
Vec3 sky_radiance(const Lighting& L, const Vec3& dir);

// Albedo and emission of a surface point (p on the surface, n its unit normal facing the viewer).
struct SurfaceSample {
  Vec3 albedo, emission;
  float gloss = 0;  // 0..1 mirror-like sky reflection (wet ground, glass)
};
SurfaceSample sample_surface(const Part& part, const Vec3& p, const Vec3& n, const Lighting& L);

// Does a surface with unit normal n need a shadow ray towards the sun?
inline bool needs_sun_ray(const Lighting& L, const Vec3& n) {
  return dot(n, L.sun_dir) > 0 && (L.sun.x + L.sun.y + L.sun.z) > 1e-4f;
}
// Where a shadow ray for a hit at p with normal n starts (off the surface, against acne).
inline Vec3 shadow_origin(const Vec3& p, const Vec3& n) { return p + n * 0.02f; }

// Outgoing radiance of a camera hit: lighting (sun_visible: the shadow ray's answer) and fog.
Vec3 shade_hit(const Scene& scene, const Lighting& L, const Hit& hit, const Vec3& p, const Vec3& view_dir,
               float distance, bool sun_visible);

// LiDAR reflectivity of a surface point in [0, 1] under the condition (snow, wetness).
float lidar_reflectivity(const Part& part, const Vec3& p, const Vec3& n, const Condition& cond);

}  // namespace comac::data::sim
