#include "comac/data/sim/props.h"

#include <algorithm>
#include <cmath>

#include "comac/data/sim/shapes.h"

namespace comac::data::sim {

const std::vector<Rgb>& facade_palette(int p) {
  static const std::vector<std::vector<Rgb>> palettes = {
      {{235, 225, 200}, {230, 215, 160}, {225, 225, 220}, {200, 200, 195}, {225, 180, 150}, {200, 210, 180},
       {190, 200, 205}, {210, 190, 160}},
      {{150, 150, 150}, {140, 90, 70}, {95, 95, 100}, {190, 170, 140}, {110, 130, 150}, {170, 160, 150}},
      {{215, 195, 160}, {200, 175, 130}, {190, 130, 90}, {235, 230, 220}, {180, 150, 120}},
      {{200, 60, 50}, {60, 120, 190}, {230, 190, 60}, {90, 160, 90}, {180, 180, 180}, {230, 120, 40},
       {130, 80, 160}},
      {{200, 80, 80}, {230, 200, 90}, {100, 150, 190}, {150, 190, 130}, {235, 235, 225}, {210, 140, 90},
       {170, 120, 170}},
  };
  return palettes[std::clamp(p, 0, static_cast<int>(palettes.size()) - 1)];
}

const std::vector<Rgb>& car_palette() {
  static const std::vector<Rgb> p = {{235, 235, 235}, {25, 25, 28},  {160, 162, 165}, {90, 92, 95},
                                     {170, 25, 25},   {30, 60, 140}, {30, 80, 50},    {200, 185, 150},
                                     {220, 220, 215}, {60, 60, 65}};
  return p;
}

const std::vector<Rgb>& cloth_palette() {
  static const std::vector<Rgb> p = {{30, 30, 35},  {200, 30, 40},  {40, 70, 150}, {230, 230, 230}, {100, 100, 100},
                                     {60, 110, 60}, {220, 180, 50}, {120, 70, 40}, {20, 40, 80},    {180, 90, 140}};
  return p;
}

int Props::poisson(float mean) {  // small means: Knuth
  float l = std::exp(-mean), p = 1;
  int k = 0;
  do {
    ++k;
    p *= rng_.uniform();
  } while (p > l && k < 1000);
  return k - 1;
}
Vec3 Props::colour(const Rgb& c, float jitter, float saturation) {
  Vec3 v = srgb(c.r, c.g, c.b) * U(1 - jitter, 1 + jitter);
  if (saturation != 1.0f) {
    float lum = 0.2126f * v.x + 0.7152f * v.y + 0.0722f * v.z;
    v = Vec3(lum, lum, lum) + (v - Vec3(lum, lum, lum)) * saturation;
    v = Vec3(std::max(v.x, 0.005f), std::max(v.y, 0.005f), std::max(v.z, 0.005f));
  }
  return v;
}
uint32_t Props::part(FineClass f, Texture t, Vec3 albedo, float refl, uint8_t flags, Vec3 albedo2) {
  Part p;
  p.fine = f;
  p.texture = t;
  p.albedo = albedo;
  p.albedo2 = albedo2;
  p.reflectivity = refl;
  p.flags = flags;
  p.seed = seed32();
  return s_.add_part(p);
}

uint32_t Props::foliage_part(FineClass fine, float shade, bool evergreen) {
  Part leaves;
  leaves.fine = fine;
  leaves.texture = Texture::Leaves;
  leaves.flags = kVegetation | kSnowable;
  leaves.albedo = Vec3(1, 1, 1) * shade;  // multiplies the season's foliage colour
  leaves.reflectivity = 0.5f;
  leaves.p[0] = evergreen ? 1.0f : 0.0f;  // evergreens keep their colour through the seasons
  leaves.seed = seed32();
  return s_.add_part(leaves);
}

void Props::tree(float x, float y, float z0) {
  bool conifer = P(st_.conifer_prob);
  float trunk_h = conifer ? U(0.8f, 1.5f) : U(2.0f, 3.8f);
  float r = conifer ? U(1.2f, 2.0f) : U(1.6f, 3.0f);
  if (season_.bare_trees && !conifer) r *= 0.75f;
  uint32_t bark = part(FineClass::Trunk, Texture::Bark, colour({85, 65, 50}), 0.3f);
  add_cylinder(s_, {x, y, z0}, {x, y, z0 + trunk_h + (conifer ? 0.5f : r * 0.5f)}, U(0.14f, 0.26f), 6, bark);
  uint32_t lp = foliage_part(FineClass::Canopy, U(0.8f, 1.2f), conifer);
  if (conifer) {
    float h = U(5, 9);
    add_cone(s_, {x, y, z0 + trunk_h}, r, h, 8, lp);
  } else {
    float zc = z0 + trunk_h + r * 0.75f;
    add_ellipsoid(s_, {x, y, zc}, {r, r, r * 0.85f}, lp, season_.bare_trees ? 0.3f : 0.18f, seed32());
    if (P(0.5f)) {  // a second, smaller crown
      const Vec3 c2{x + U(-0.8f, 0.8f) * r, y + U(-0.8f, 0.8f) * r, zc + U(-0.3f, 0.4f) * r};  // in order
      const float k = U(0.5f, 0.75f);
      const uint32_t bumps = seed32();
      add_ellipsoid(s_, c2, Vec3(r, r, r * 0.8f) * k, lp, 0.2f, bumps);
    }
  }
}

void Props::bush(float x, float y, float z) {
  const float shade = U(0.7f, 1.1f);
  uint32_t p = foliage_part(FineClass::Bush, shade, P(0.4f));
  float rx = U(0.5f, 1.3f), ry = U(0.5f, 1.3f), rz = U(0.45f, 0.9f);
  add_ellipsoid(s_, {x, y, z + rz * 0.7f}, {rx, ry, rz}, p, 0.2f, seed32());
}

void Props::hedge(float x0, float x1, float y, float z) {
  uint32_t p = foliage_part(FineClass::Bush, U(0.75f, 1.0f), true);  // evergreen (privet, yew)
  const float depth = U(0.7f, 1.1f), height = U(0.9f, 1.8f);
  add_box(s_, (x0 + x1) / 2, y, z, x1 - x0, depth, height, 0, p);
}

void Props::fence(float x0, float x1, float y, float z) {
  bool wood = P(0.5f);
  Vec3 c = wood ? colour({125, 90, 60}) : colour({60, 75, 65});
  uint32_t p = part(FineClass::Fence, wood ? Texture::Wood : Texture::Metal, c, 0.3f, kSnowable);
  float h = U(0.9f, 1.5f);
  float gate = U(x0 + 1.5f, x1 - 1.5f);
  for (float x = x0; x < x1 - 0.1f;) {
    float e = std::min(x + 2.5f, x1);
    if (!(gate > x && gate < e)) {
      add_box(s_, x, y, z, 0.08f, 0.08f, h, 0, p);
      if (wood && P(0.5f)) {  // board panel
        add_box(s_, (x + e) / 2, y, z + 0.1f, e - x, 0.04f, h - 0.15f, 0, p);
      } else {
        add_box(s_, (x + e) / 2, y, z + h * 0.35f, e - x, 0.05f, 0.06f, 0, p);
        add_box(s_, (x + e) / 2, y, z + h - 0.1f, e - x, 0.05f, 0.06f, 0, p);
      }
    }
    x = e;
  }
}

void Props::lamp_post(float x, float y, float arm) {
  uint32_t metal = part(FineClass::Pole, Texture::Metal, colour({110, 112, 115}), 0.4f, kSnowable);
  const float h = U(7.0f, 8.5f);
  add_cylinder(s_, {x, y, 0}, {x, y, h}, 0.09f, 6, metal);
  add_box(s_, x, y + arm / 2, h - 0.15f, 0.1f, std::fabs(arm), 0.1f, 0, metal);
  uint32_t head = part(FineClass::Pole, Texture::LampHead, colour({70, 70, 72}), 0.4f);
  add_box(s_, x, y + arm, h - 0.35f, 0.6f, 0.3f, 0.25f, 0, head);
  s_.add_lamp({{x, y + arm, h - 0.45f}, srgb(255, 214, 160)});
}

void Props::sign(float x, float y, float facing) {
  uint32_t metal = part(FineClass::Pole, Texture::Metal, colour({150, 152, 155}), 0.4f);
  const float h = U(2.0f, 2.4f);
  add_cylinder(s_, {x, y, 0}, {x, y, h + 0.3f}, 0.04f, 6, metal);
  int kind = I(0, 3);
  Vec3 ring, inner;
  switch (kind) {
    case 0: ring = srgb(200, 20, 25), inner = srgb(235, 235, 230); break;   // prohibition
    case 1: ring = srgb(20, 70, 170), inner = srgb(20, 70, 170); break;     // mandatory
    case 2: ring = srgb(200, 20, 25), inner = srgb(240, 240, 235); break;   // warning
    default: ring = srgb(240, 190, 20), inner = srgb(240, 190, 20); break;  // priority
  }
  uint32_t face = part(FineClass::TrafficSign, Texture::SignFace, ring, 0.9f, 0, inner);
  const float xf = x + 0.05f * facing;
  s_.edit_part(face).p[0] = facing;
  s_.edit_part(face).origin = {xf, y, h + 0.3f + (kind == 2 ? 0.02f : 0.0f)};
  if (kind == 2) {
    // triangle plate
    Vec3 c(xf, y, h + 0.3f);
    float r = 0.42f;
    uint32_t a = s_.add_vertex(c + Vec3(0, -r, -0.22f)), bb = s_.add_vertex(c + Vec3(0, r, -0.22f)),
             t = s_.add_vertex(c + Vec3(0, 0, 0.5f));
    s_.add_triangle(a, bb, t, face);
  } else {
    add_cylinder(s_, {xf - 0.015f, y, h + 0.3f}, {xf + 0.015f, y, h + 0.3f}, 0.32f, 8, face);
  }
}

void Props::traffic_light(float x, float y, float facing) {
  uint32_t metal = part(FineClass::Pole, Texture::Metal, colour({90, 92, 95}), 0.4f);
  add_cylinder(s_, {x, y, 0}, {x, y, 3.4f}, 0.08f, 6, metal);
  Part h;
  h.fine = FineClass::TrafficLight;
  h.texture = Texture::TrafficLight;
  h.albedo = srgb(30, 30, 30);
  h.reflectivity = 0.3f;
  h.p[0] = static_cast<float>(I(0, 2));  // lamp lit: 0 red, 1 yellow, 2 green
  h.p[1] = 3.4f;                         // housing base height
  h.yaw = facing;
  h.seed = seed32();
  uint32_t hp = s_.add_part(h);
  add_box(s_, x, y, 3.4f, 0.3f, 0.35f, 0.95f, facing, hp);
}

void Props::car(float x, float y, float yaw) {
  int type = I(0, 9);
  const auto& pal = car_palette();
  Vec3 paint = colour(pal[rng_.below(pal.size())], 0.05f);
  FineClass cls = type == 9 ? FineClass::Truck : FineClass::Car;
  uint32_t body = part(cls, Texture::CarPaint, paint, 0.35f, kSnowable | kWettable);
  uint32_t glass = part(cls, Texture::CarGlass, srgb(30, 35, 40), 0.1f, kSnowable, paint);
  uint32_t rubber = part(cls, Texture::Rubber, srgb(20, 20, 20), 0.1f);
  float Lc, Wc, zb, hb, hc, tl, shift;
  switch (type) {
    case 0: case 1: case 2: case 3: Lc = U(4.3f, 4.8f), Wc = 1.8f, zb = 0.3f, hb = 0.72f, hc = 0.58f, tl = 2.2f, shift = -0.2f; break;  // sedan
    case 4: case 5: Lc = U(3.7f, 4.1f), Wc = 1.72f, zb = 0.3f, hb = 0.75f, hc = 0.65f, tl = 2.1f, shift = -0.5f; break;  // hatchback
    case 6: case 7: Lc = U(4.5f, 4.9f), Wc = 1.9f, zb = 0.4f, hb = 0.85f, hc = 0.72f, tl = 2.8f, shift = -0.3f; break;  // SUV
    case 8: Lc = U(4.8f, 5.4f), Wc = 2.0f, zb = 0.35f, hb = 1.55f, hc = 0.45f, tl = 3.2f, shift = -0.6f; break;  // van
    default: Lc = U(6.5f, 8.0f), Wc = 2.4f, zb = 0.45f, hb = 2.4f, hc = 0.0f, tl = 0, shift = 0; break;  // box truck
  }
  const float c = std::cos(yaw), s = std::sin(yaw);
  auto at = [&](float lx, float ly) { return Vec3(x + c * lx - s * ly, y + s * lx + c * ly, 0); };
  // Texture frame, and the lamp zone on the front and back faces: lateral centre, bottom, top.
  // (Fetched here: a Part reference does not survive the adding of further parts.)
  Part& bp = s_.edit_part(body);
  bp.origin = {x, y, 0};
  bp.yaw = yaw;
  bp.p[0] = Wc / 2 - 0.3f;
  bp.p[1] = zb + hb - 0.32f;
  bp.p[2] = zb + hb - 0.12f;
  add_tapered_box(s_, x, y, zb, Lc, Wc, hb, Lc - 0.15f, Wc - 0.08f, 0, yaw, body);
  if (hc > 0) {
    Vec3 cc = at(shift, 0);
    add_tapered_box(s_, cc.x, cc.y, zb + hb, tl + 0.5f, Wc - 0.12f, hc, tl - 0.4f, Wc - 0.35f, -0.1f, yaw, glass);
  } else {  // truck: cab at the front
    Vec3 cc = at(Lc / 2 + 0.9f, 0);
    uint32_t cab = part(cls, Texture::CarPaint, colour({235, 235, 235}), 0.35f, kSnowable);
    add_box(s_, cc.x, cc.y, zb, 1.8f, Wc - 0.1f, 2.0f, yaw, cab);
    Vec3 gc = at(Lc / 2 + 1.75f, 0);
    add_box(s_, gc.x, gc.y, zb + 1.1f, 0.1f, Wc - 0.3f, 0.75f, yaw, glass);
  }
  float r = type == 9 ? 0.45f : 0.33f, ax = Lc / 2 - 0.8f;
  for (float fx : {-ax, ax})
    for (float fy : {-1.0f, 1.0f}) {
      Vec3 w0 = at(fx, fy * (Wc / 2 - 0.22f)), w1 = at(fx, fy * (Wc / 2 + 0.01f));
      w0.z = w1.z = r;
      add_cylinder(s_, w0, w1, r, 8, rubber);
    }
}

void Props::person(float x, float y, float yaw, FineClass cls, float z0, bool seated) {
  const auto& cp = cloth_palette();
  float h = U(1.55f, 1.92f);
  uint32_t top = part(cls, Texture::Cloth, colour(cp[rng_.below(cp.size())]), 0.3f);
  uint32_t legs = part(cls, Texture::Cloth, colour(cp[rng_.below(cp.size())]), 0.3f);
  Vec3 skin_c = P(0.5f) ? colour({225, 185, 160}) : (P(0.5f) ? colour({170, 120, 90}) : colour({110, 75, 55}));
  uint32_t skin = part(cls, Texture::Skin, skin_c, 0.3f);
  const float c = std::cos(yaw), s = std::sin(yaw);
  auto at = [&](float lx, float ly) { return Vec3(x + c * lx - s * ly, y + s * lx + c * ly, 0); };
  float leg = 0.47f * h, torso = 0.32f * h;
  float zt = z0 + leg;
  if (!seated) {
    float stride = U(-0.15f, 0.15f);
    for (float sgn : {-1.0f, 1.0f}) {
      Vec3 p = at(sgn * stride, sgn * 0.1f);
      add_box(s_, p.x, p.y, z0, 0.15f, 0.14f, leg, yaw, legs);
    }
  } else {
    for (float sgn : {-1.0f, 1.0f}) {
      Vec3 p = at(0.15f, sgn * 0.1f);
      add_box(s_, p.x, p.y, z0 - 0.35f, 0.14f, 0.13f, 0.55f, yaw, legs);
    }
  }
  add_tapered_box(s_, x, y, zt, 0.24f, 0.40f, torso, 0.22f, 0.44f, seated ? 0.08f : 0.0f, yaw, top);
  for (float sgn : {-1.0f, 1.0f}) {
    Vec3 p = at(seated ? 0.18f : U(-0.08f, 0.08f), sgn * 0.27f);
    add_box(s_, p.x, p.y, zt + torso * 0.12f, 0.09f, 0.09f, torso * 0.88f, yaw, top);
  }
  Vec3 hc = at(seated ? 0.08f : 0.0f, 0);
  add_ellipsoid(s_, {hc.x, hc.y, zt + torso + 0.13f}, {0.1f, 0.09f, 0.12f}, skin);
}

void Props::bicycle(float x, float y, float yaw, float lift, bool rider) {
  const auto& pal = car_palette();
  uint32_t frame = part(FineClass::Bicycle, Texture::Metal, colour(pal[rng_.below(pal.size())]), 0.4f);
  uint32_t tyre = part(FineClass::Bicycle, Texture::Rubber, srgb(25, 25, 25), 0.1f);
  const float c = std::cos(yaw), s = std::sin(yaw);
  auto at = [&](float lx, float ly, float z) { return Vec3(x + c * lx - s * ly, y + s * lx + c * ly, z + lift); };
  const float r = 0.34f;
  for (float fx : {-0.52f, 0.52f}) add_cylinder(s_, at(fx, -0.025f, r), at(fx, 0.025f, r), r, 10, tyre);
  add_cylinder(s_, at(-0.52f, 0, r), at(0.05f, 0, 0.55f), 0.025f, 4, frame);
  add_cylinder(s_, at(0.05f, 0, 0.55f), at(0.45f, 0, 0.85f), 0.025f, 4, frame);
  add_cylinder(s_, at(-0.15f, 0, 0.85f), at(0.45f, 0, 0.85f), 0.025f, 4, frame);
  add_cylinder(s_, at(0.52f, 0, r), at(0.45f, 0, 1.0f), 0.025f, 4, frame);
  add_cylinder(s_, at(0.45f, -0.28f, 1.0f), at(0.45f, 0.28f, 1.0f), 0.02f, 4, frame);
  add_cylinder(s_, at(-0.15f, 0, 0.85f), at(-0.2f, 0, 0.98f), 0.025f, 4, frame);
  if (rider) person(x - 0.05f * c, y - 0.05f * s, yaw, FineClass::Bicyclist, lift + 0.98f, true);
}

void Props::bin(float x, float y, float z) {
  Rgb bc = P(0.4f) ? Rgb{40, 90, 50} : (P(0.5f) ? Rgb{60, 60, 65} : Rgb{40, 70, 140});
  uint32_t p = part(FineClass::Bin, Texture::Plain, colour(bc), 0.3f, kSnowable);
  const float height = U(0.9f, 1.15f), yaw = U(-0.2f, 0.2f);
  add_box(s_, x, y, z, 0.6f, 0.6f, height, yaw, p);
}

void Props::cones(float x, float y, float z) {
  uint32_t p = part(FineClass::Cone, Texture::Stripes, srgb(235, 90, 20), 0.6f, 0, srgb(240, 240, 240));
  int k = I(2, 5);
  for (int j = 0; j < k; ++j) {
    Vec3 b(x + j * U(1.2f, 2.0f), y, z);
    add_box(s_, b.x, b.y, b.z, 0.38f, 0.38f, 0.04f, 0, p);
    add_cone(s_, b + Vec3(0, 0, 0.04f), 0.16f, 0.68f, 8, p);
  }
}

}  // namespace comac::data::sim
