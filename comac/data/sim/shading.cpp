#include "comac/data/sim/shading.h"

#include <algorithm>
#include <cmath>

#include "comac/data/sim/hash_noise.h"
#include "tensor/random.h"

namespace comac::data::sim {

namespace {

inline float luminance(const Vec3& c) { return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z; }
inline Vec3 grey(float v) { return {v, v, v}; }
inline float frac(float x) { return x - std::floor(x); }

// Overcast turns the sky grey and bright-ish, whatever its clear-sky colour.
Vec3 overcast_sky(const Vec3& clear, float overcast, float level) {
  return lerp(clear, grey(luminance(clear) * 0.4f + 0.6f * level), overcast);
}

}  // namespace

void make_lighting(Lighting& L, const Condition& cond, const SceneStyle& style, const Scene& scene,
                   const Vec3& ego, float yaw, uint64_t sequence_seed) {
  const Illumination& il = cond.light;
  const Weather& w = cond.weather;
  float elev = il.sun_elevation_deg, az = il.sun_azimuth_deg;
  if (il.sun_jitter > 0) {
    Rng r(sequence_seed ^ 0x5a5a5a5aull);
    az = r.uniform(-180.0f, 180.0f);
    elev = r.uniform(25.0f, 65.0f);
  }
  float e = deg2rad(elev), a = deg2rad(az);
  L.sun_dir = normalize(Vec3(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e)));
  float sun_scale = il.sun_intensity * (1.0f - 0.92f * w.overcast);
  L.sun = il.sun_colour * sun_scale;
  // The grey level of an overcast sky follows the daylight available.
  float level = 0.55f * il.sky_intensity * std::min(1.0f, il.sun_intensity / 3.2f + 0.02f);
  L.sky_zenith = overcast_sky(il.sky_zenith * il.sky_intensity, w.overcast, level);
  L.sky_horizon = overcast_sky(il.sky_horizon * il.sky_intensity, w.overcast, level * 1.1f);
  L.fog_density = w.fog_density;
  L.fog_colour = w.fog_tint * luminance(L.sky_horizon) * 1.25f + L.sun * 0.02f;
  L.exposure = il.exposure;
  L.emissive = il.emissive;
  L.car_lights = il.headlights > 0 ? 1.0f : 0.0f;
  L.lit_windows = il.lit_windows;
  L.lamp_glow = il.lamps > 0 ? 1.0f : 0.0f;
  L.condition = &cond;
  L.style = &style;
  L.spots.clear();
  const float c = std::cos(yaw), s = std::sin(yaw);
  if (il.headlights > 0) {
    // Two low beams 1.2 m ahead of the LiDAR at 0.7 m above the road, 1.5 deg down.
    Vec3 fwd = normalize(Vec3(c, s, -0.026f));
    for (float side : {-0.7f, 0.7f}) {
      Spot h;
      h.position = ego + rotate_z(Vec3(1.2f, side, 0), c, s);
      h.position.z = 0.7f;
      h.direction = fwd;
      h.intensity = Vec3(1.0f, 0.97f, 0.9f) * il.headlights;
      h.cos_inner = std::cos(deg2rad(12));
      h.cos_outer = std::cos(deg2rad(30));
      h.max_dist = 80;
      L.spots.push_back(h);
    }
  }
  if (il.lamps > 0) {
    for (const Lamp& lamp : scene.lamps()) {
      Vec3 d = lamp.position - ego;
      if (d.x * c + d.y * s < -15 || length(d) > 90) continue;  // behind or far
      Spot p;
      p.position = lamp.position;
      p.direction = {0, 0, -1};
      p.intensity = lamp.colour * il.lamps;
      p.cos_inner = std::cos(deg2rad(30));
      p.cos_outer = std::cos(deg2rad(62));
      p.max_dist = 30;
      L.spots.push_back(p);
    }
  }
}

Vec3 sky_radiance(const Lighting& L, const Vec3& d) {
  float t = clamp01(d.z * 1.6f + 0.05f);
  Vec3 sky = lerp(L.sky_horizon, L.sky_zenith, std::sqrt(t));
  float cs = dot(d, L.sun_dir);
  if (cs > 0.9f) {  // halo and disc
    float halo = (cs - 0.9f) * 10.0f;
    halo = halo * halo * halo;
    sky += L.sun * (0.25f * halo);
    if (cs > 0.99996f) sky += L.sun * 6.0f;
  }
  if (d.z < 0) sky = L.sky_horizon * 0.8f;  // below the horizon (only seen through gaps)
  return sky;
}

namespace {

// Local horizontal coordinate along a vertical face (for facades and boards).
inline float face_u(const Vec3& p, const Vec3& n, const Vec3& origin) {
  return std::fabs(n.x) > std::fabs(n.y) ? p.y - origin.y : p.x - origin.x;
}

Vec3 foliage(const Part& part, const Vec3& p, const Season& season, float detail) {
  float evergreen = part.p[0];
  Vec3 a = evergreen > 0.5f ? srgb(28, 60, 30) : season.foliage_a;
  Vec3 b = evergreen > 0.5f ? srgb(40, 75, 38) : season.foliage_b;
  uint32_t sd = part.seed;
  Vec3 base = lerp(a, b, fbm2(p.x * 1.3f + p.z, p.y * 1.3f - p.z, sd));
  float leaf = value_noise2(p.x * 9.0f + p.z * 5.0f, p.y * 9.0f - p.z * 7.0f, sd + 5);
  base = base * (0.55f + 0.75f * (0.5f + (leaf - 0.5f) * (0.4f + 0.6f * detail)));
  if (season.blossom > 0 && evergreen < 0.5f &&
      value_noise2(p.x * 4.0f + p.z * 3, p.y * 4.0f + p.z * 2, sd + 9) > 1.0f - season.blossom)
    base = srgb(235, 200, 215);
  return base * part.albedo;
}

}  // namespace

SurfaceSample sample_surface(const Part& part, const Vec3& p, const Vec3& n, const Lighting& L) {
  const Condition& cond = *L.condition;
  const Season& season = cond.season;
  const float detail = L.style ? L.style->texture_detail : 1.0f;
  SurfaceSample s;
  s.albedo = part.albedo;
  const uint32_t sd = part.seed;
  switch (part.texture) {
    case Texture::Plain:
      s.albedo = part.albedo * (1.0f + 0.15f * detail * (value_noise2(p.x * 3 + p.z, p.y * 3 + p.z, sd) - 0.5f));
      break;
    case Texture::Asphalt: {
      float grain = value_noise2(p.x * 7.0f, p.y * 7.0f, 11);
      float patch = fbm2(p.x * 0.15f, p.y * 0.4f, 12);
      s.albedo = part.albedo * (0.78f + detail * (0.25f * grain + 0.3f * (patch - 0.5f)) + (1 - detail) * 0.12f);
      break;
    }
    case Texture::Marking:
      s.albedo = part.albedo * (0.8f + 0.2f * value_noise2(p.x * 4, p.y * 20, 13));
      break;
    case Texture::Paving: {
      float size = part.p[0] > 0 ? part.p[0] : 0.5f;
      float u = frac(p.x / size), v = frac(p.y / size);
      float joint = (u < 0.06f || v < 0.06f) ? 0.65f : 1.0f;
      float slab = 0.9f + 0.2f * detail * cell_value(p.x / size, p.y / size, sd);
      s.albedo = part.albedo * joint * slab;
      if (n.z < 0.5f) s.albedo = part.albedo * 0.9f;  // the kerb-side face
      break;
    }
    case Texture::Concrete:
      s.albedo = part.albedo * (0.85f + 0.25f * detail * value_noise2(p.x * 5 + p.z * 5, p.y * 5, sd));
      break;
    case Texture::Facade: {
      if (n.z > 0.5f) {
        s.albedo = part.albedo * 0.7f;
        break;
      }
      float u = face_u(p, n, part.origin), z = p.z;
      const float spacing = part.p[0], fh = part.p[1], ww = part.p[2], wh = part.p[3];
      const float ground = 3.8f;
      int floor;
      float vf;  // position within the floor, 0..1
      if (z < ground) {
        floor = 0;
        vf = z / ground;
      } else {
        float k = (z - ground) / fh;
        floor = 1 + static_cast<int>(k);
        vf = k - std::floor(k);
      }
      float cu = u / spacing;
      int col = static_cast<int>(std::floor(cu));
      float fu = cu - col;
      float plaster = 0.92f + 0.12f * detail * value_noise2(u * 2.0f, z * 2.0f, sd);
      s.albedo = part.albedo * plaster;
      bool window, frame_band;
      if (floor == 0) {
        window = std::fabs(fu - 0.5f) < 0.36f && vf > 0.12f && vf < 0.72f;
        frame_band = std::fabs(fu - 0.5f) < 0.40f && vf > 0.09f && vf < 0.76f;
      } else {
        window = std::fabs(fu - 0.5f) < ww / 2 && vf > 0.28f && vf < 0.28f + wh;
        frame_band = std::fabs(fu - 0.5f) < ww / 2 + 0.06f && vf > 0.24f && vf < 0.32f + wh;
      }
      if (vf < 0.03f && floor > 0) s.albedo = part.albedo * 0.75f;  // floor cornice
      if (frame_band && !window) s.albedo = lerp(part.albedo, grey(0.7f), 0.6f);
      if (window) {
        float r = lattice(col, floor, sd);
        s.albedo = part.albedo2 * (0.7f + 0.6f * r);
        s.gloss = 0.35f;
        if (L.lit_windows > 0 && r < L.lit_windows)
          s.emission = Vec3(1.0f, 0.66f, 0.30f) * (0.3f + 0.4f * lattice(col + 7, floor, sd + 1));
      }
      break;
    }
    case Texture::Roof:
      s.albedo = part.albedo * (0.8f + 0.3f * detail * (frac(p.z * 6.0f) < 0.2f ? 0.0f : 0.6f) +
                                0.15f * value_noise2(p.x, p.y, sd));
      break;
    case Texture::Grass: {
      float sand = part.p[0];
      Vec3 g = season.grass * (0.7f + 0.6f * (0.5f + (fbm2(p.x * 1.2f, p.y * 1.2f, 21) - 0.5f) * detail));
      Vec3 sd_c = part.albedo * (0.85f + 0.3f * detail * value_noise2(p.x * 3, p.y * 3, 22));
      s.albedo = lerp(g, sd_c, sand);
      break;
    }
    case Texture::Leaves:
      s.albedo = foliage(part, p, season, detail);
      break;
    case Texture::Bark:
      s.albedo = part.albedo * (0.65f + 0.5f * value_noise2(p.x * 12 + p.y * 12, p.z * 2.5f, sd));
      break;
    case Texture::Metal:
      s.albedo = part.albedo * (0.92f + 0.12f * value_noise2(p.x * 2 + p.y * 2, p.z * 2, sd));
      s.gloss = 0.1f;
      break;
    case Texture::SignFace: {
      // p[0]: +1 / -1, the face looks along +x / -x; origin: the plate centre. Back: plain metal.
      float dy = p.y - part.origin.y, dz = p.z - part.origin.z;
      bool front = n.x * part.p[0] > 0.5f;
      s.albedo = front ? (dy * dy + dz * dz > 0.22f * 0.22f ? part.albedo : part.albedo2) : grey(0.3f);
      break;
    }
    case Texture::CarPaint: {
      s.albedo = part.albedo;
      s.gloss = 0.15f;
      const float c = std::cos(part.yaw), sn = std::sin(part.yaw);
      Vec3 d = p - part.origin;
      float ly = -sn * d.x + c * d.y;
      float fwd = n.x * c + n.y * sn;
      bool lamp_zone = std::fabs(std::fabs(ly) - part.p[0]) < 0.14f && p.z > part.p[1] && p.z < part.p[2];
      if (lamp_zone && fwd > 0.7f) {
        s.albedo = grey(0.8f);
        if (L.car_lights > 0) s.emission = Vec3(1.0f, 0.95f, 0.85f) * 1.6f;
      } else if (lamp_zone && fwd < -0.7f) {
        s.albedo = srgb(150, 20, 20);
        if (L.car_lights > 0) s.emission = Vec3(0.9f, 0.05f, 0.03f) * 0.8f;
      }
      break;
    }
    case Texture::CarGlass:
      if (n.z > 0.75f) {
        s.albedo = part.albedo2;  // roof in the body colour
        s.gloss = 0.15f;
      } else {
        s.albedo = part.albedo;
        s.gloss = 0.5f;
      }
      break;
    case Texture::Rubber:
      s.albedo = part.albedo;
      break;
    case Texture::Cloth:
      s.albedo = part.albedo * (0.85f + 0.3f * value_noise2(p.x * 6 + p.y * 6, p.z * 6, sd));
      break;
    case Texture::Skin:
      s.albedo = part.albedo;
      break;
    case Texture::Wood: {
      float u = face_u(p, n, Vec3());
      s.albedo = part.albedo * ((frac(u * 7.0f) < 0.12f) ? 0.5f : (0.85f + 0.3f * value_noise2(u * 20, p.z * 2, sd)));
      break;
    }
    case Texture::TrafficLight: {
      s.albedo = part.albedo;
      const float c = std::cos(part.yaw), sn = std::sin(part.yaw);
      // The lamps are on the face whose normal points along -facing (towards the approaching car).
      float face = -(n.x * c + n.y * sn);
      if (face > 0.7f) {
        float dz = p.z - part.p[1];
        int lit = static_cast<int>(part.p[0]);
        const Vec3 cols[3] = {{1.0f, 0.08f, 0.05f}, {1.0f, 0.6f, 0.05f}, {0.1f, 1.0f, 0.35f}};
        for (int k = 0; k < 3; ++k) {
          float zc = 0.78f - 0.29f * k;  // red on top
          if (std::fabs(dz - zc) < 0.11f) {
            bool on = (2 - lit) == k;  // lit 0 = red (top), 2 = green (bottom)
            s.albedo = cols[k] * 0.05f;
            if (on) s.emission = cols[k] * (1.2f * std::max(L.emissive, 0.6f));
          }
        }
      }
      break;
    }
    case Texture::Stripes:
      s.albedo = (p.z > 0.32f && p.z < 0.48f) ? part.albedo2 : part.albedo;
      break;
    case Texture::LampHead:
      s.albedo = part.albedo;
      if (n.z < -0.5f && L.lamp_glow > 0) s.emission = Vec3(1.0f, 0.85f, 0.6f) * 3.0f;
      break;
  }
  // Seasons and weather on top of the texture.
  if (season.leaf_litter > 0 && (part.texture == Texture::Paving || part.texture == Texture::Grass) &&
      value_noise2(p.x * 2.5f, p.y * 2.5f, 31) > 1.0f - season.leaf_litter)
    s.albedo = lerp(s.albedo, lerp(srgb(150, 70, 20), srgb(190, 130, 30), value_noise2(p.x * 9, p.y * 9, 32)), 0.85f);
  if (season.snow > 0 && (part.flags & kSnowable) && n.z > 0.45f) {
    float cover = season.snow * smoothstep(0.45f, 0.85f, n.z) * (0.75f + 0.35f * fbm2(p.x * 0.8f, p.y * 0.8f, 41));
    if (part.texture == Texture::Asphalt || part.texture == Texture::Marking) {
      // Slush on the carriageway, cleared in two wheel tracks per lane (p[0]: lane width).
      const float lw = part.p[0] > 0 ? part.p[0] : 3.3f;
      float f = frac(std::fabs(p.y) / lw) * lw - 0.5f * lw;  // from the lane centre
      float track = std::fabs(std::fabs(f) - 0.78f);
      cover *= 0.6f * smoothstep(0.18f, 0.45f, track);
    }
    s.albedo = lerp(s.albedo, srgb(235, 238, 245), clamp01(cover));
    s.gloss *= 1 - clamp01(cover);
  }
  if (cond.weather.wetness > 0 && (part.flags & kWettable) && n.z > 0.6f) {
    s.albedo = s.albedo * (1.0f - 0.45f * cond.weather.wetness);
    s.gloss = std::max(s.gloss, 0.45f * cond.weather.wetness);
  }
  return s;
}

Vec3 shade_hit(const Scene& scene, const Lighting& L, const Hit& hit, const Vec3& p, const Vec3& view, float dist,
               bool sun_visible) {
  const Part& part = scene.part(hit.part);
  const Vec3& n = hit.normal;
  SurfaceSample s = sample_surface(part, p, n, L);
  // Sun with a hard shadow.
  Vec3 irr;
  if (sun_visible && needs_sun_ray(L, n)) irr = L.sun * dot(n, L.sun_dir);
  // Sky ambient: up-facing surfaces see the zenith, vertical ones the horizon and the ground.
  float up = n.z;
  Vec3 amb = lerp(L.sky_horizon * 0.55f, L.sky_zenith * 0.9f + L.sky_horizon * 0.2f, clamp01(0.5f + 0.5f * up));
  irr += amb + L.sun * (0.06f * clamp01(0.5f - 0.5f * up));  // ground bounce
  // Headlights and lamps (no shadows).
  for (const Spot& sp : L.spots) {
    Vec3 d = sp.position - p;
    float d2 = dot(d, d);
    if (d2 > sp.max_dist * sp.max_dist) continue;
    float inv = 1.0f / std::sqrt(d2);
    Vec3 l = d * inv;
    float nl = dot(n, l);
    if (nl <= 0) continue;
    float cone = 1.0f;
    if (sp.cos_outer >= -1) {
      float ca = -dot(l, sp.direction);
      cone = smoothstep(sp.cos_outer, sp.cos_inner, ca);
      if (cone <= 0) continue;
    }
    irr += sp.intensity * (nl * cone / std::max(d2, 1.0f));
  }
  Vec3 rad = s.albedo * irr + s.emission;
  if (s.gloss > 0) {
    // Mirror-like reflection of the sky (wet road, glass).
    Vec3 r = view - n * (2 * dot(view, n));
    float cosv = clamp01(-dot(view, n));
    float fres = 0.04f + 0.96f * std::pow(1 - cosv, 5.0f);
    rad = rad * (1 - s.gloss * fres) + sky_radiance(L, r.z > 0 ? r : Vec3(r.x, r.y, -r.z)) * (s.gloss * fres);
  }
  if (L.fog_density > 0) {
    float T = std::exp(-L.fog_density * dist);
    rad = rad * T + L.fog_colour * (1 - T);
  }
  return rad;
}

float lidar_reflectivity(const Part& part, const Vec3& p, const Vec3& n, const Condition& cond) {
  float r = part.reflectivity;
  if (cond.season.snow > 0 && (part.flags & kSnowable) && n.z > 0.45f)
    r = r + (0.8f - r) * cond.season.snow * smoothstep(0.45f, 0.85f, n.z);
  if (cond.weather.wetness > 0 && (part.flags & kWettable) && n.z > 0.6f) r *= 1.0f - 0.5f * cond.weather.wetness;
  (void)p;
  return r;
}

}  // namespace comac::data::sim
