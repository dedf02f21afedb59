#include "comac/data/sim/street.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "comac/data/sim/shapes.h"
#include "tensor/error.h"
#include "tensor/random.h"

namespace comac::data::sim {

namespace {

constexpr float kCurbWidth = 0.25f;
constexpr float kRoadZ = 0.0f;      // carriageway surface
constexpr float kGroundZ = -0.02f;  // base terrain, below everything else
constexpr float kYardZ = 0.10f;     // lawns beside the sidewalk

struct Rgb {
  int r, g, b;
};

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

class Builder {
 public:
  Builder(Scene& s, const SceneStyle& st, const Season& season, uint64_t seed, float length)
      : s_(s), st_(st), season_(season), rng_(seed), L_(length) {
    W2_ = st.lanes * st.lane_width / 2 + st.parking_width;
    y_sw0_ = W2_ + kCurbWidth;           // behind the curb: the verge, then the paving
    y_pav0_ = y_sw0_ + st.verge_width;
    y_front_ = y_pav0_ + st.sidewalk_width;
  }

  Street build(float ego_x0, float ego_x1) {
    street_.length = L_;
    street_.road_half = W2_;
    street_.ego_y = -(W2_ - st_.parking_width - st_.lane_width / 2);
    street_.ego_x_begin = ego_x0;
    street_.ego_x_end = ego_x1;
    plan_intersections();
    ground();
    markings();
    for (int side : {-1, 1}) {
      for (auto [a, b] : segments()) {
        sidewalk(side, a, b);
        lots(side, a, b);
        street_furniture(side, a, b);
        parked_cars(side, a, b);
      }
    }
    for (auto [g0, g1] : gaps_) intersection(g0, g1);
    far_end();
    traffic();
    pedestrians();
    bikes();
    objects();
    return street_;
  }

 private:
  // ---------------------------------------------------------------- helpers
  float U(float a, float b) { return rng_.uniform(a, b); }
  bool P(float p) { return rng_.uniform() < p; }
  int I(int a, int b) { return a + static_cast<int>(rng_.below(static_cast<uint64_t>(b - a + 1))); }
  uint32_t seed32() { return static_cast<uint32_t>(rng_.next_u64()); }
  int poisson(float mean) {  // small means: Knuth
    float l = std::exp(-mean), p = 1;
    int k = 0;
    do {
      ++k;
      p *= rng_.uniform();
    } while (p > l && k < 1000);
    return k - 1;
  }
  Vec3 colour(const Rgb& c, float jitter = 0.06f, float saturation = 1.0f) {
    Vec3 v = srgb(c.r, c.g, c.b) * U(1 - jitter, 1 + jitter);
    if (saturation != 1.0f) {
      float lum = 0.2126f * v.x + 0.7152f * v.y + 0.0722f * v.z;
      v = Vec3(lum, lum, lum) + (v - Vec3(lum, lum, lum)) * saturation;
      v = Vec3(std::max(v.x, 0.005f), std::max(v.y, 0.005f), std::max(v.z, 0.005f));
    }
    return v;
  }
  uint32_t part(FineClass f, Texture t, Vec3 albedo, float refl, uint8_t flags = 0, Vec3 albedo2 = {}) {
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
  bool in_gap(float x, float margin) const {
    for (auto [g0, g1] : gaps_)
      if (x > g0 - margin && x < g1 + margin) return true;
    return false;
  }
  // Is (x, y) inside the swept corridor of the ego vehicle?
  bool in_ego_corridor(float x, float y, float half_len) const {
    return x + half_len > street_.ego_x_begin - 8 && x - half_len < street_.ego_x_end + 12 &&
           std::fabs(y - street_.ego_y) < st_.lane_width / 2 + 0.6f;
  }

  // ---------------------------------------------------------------- layout
  void plan_intersections() {
    if (st_.intersection_spacing <= 0) return;
    float x = U(0.4f, 0.9f) * st_.intersection_spacing;
    while (x < L_ - 25) {
      float w = U(8, 11);
      gaps_.push_back({x, x + w});
      x += w + st_.intersection_spacing * U(0.7f, 1.3f);
    }
  }
  std::vector<std::pair<float, float>> segments() const {
    std::vector<std::pair<float, float>> seg;
    float a = -60;
    for (auto [g0, g1] : gaps_) {
      seg.push_back({a, g0});
      a = g1;
    }
    seg.push_back({a, L_});
    return seg;
  }

  void ground() {
    Vec3 g = st_.sand > 0 ? srgb(190, 165, 125) : srgb(80, 120, 50);
    uint32_t terrain = part(FineClass::Grass, Texture::Grass, g, 0.45f, kSnowable | kVegetation);
    s_.edit_part(terrain).p[0] = st_.sand;  // the terrain's sand share
    add_quad(s_, {-80, -250, kGroundZ}, {L_ + 250, -250, kGroundZ}, {L_ + 250, 250, kGroundZ},
             {-80, 250, kGroundZ}, terrain);
    asphalt_ = part(FineClass::Road, Texture::Asphalt, srgb(88, 88, 90), 0.18f, kSnowable | kWettable);
    s_.edit_part(asphalt_).p[0] = st_.lane_width;  // wheel tracks in the snow
    add_quad(s_, {-60, -W2_, kRoadZ}, {L_ + 12, -W2_, kRoadZ}, {L_ + 12, W2_, kRoadZ}, {-60, W2_, kRoadZ}, asphalt_);
    yard_ = terrain_part();
  }
  uint32_t terrain_part() {
    Vec3 g = st_.sand > 0 ? srgb(195, 170, 130) : srgb(80, 120, 50);
    uint32_t p = part(FineClass::Grass, Texture::Grass, g, 0.45f, kSnowable | kVegetation);
    s_.edit_part(p).p[0] = st_.sand;
    return p;
  }

  void markings() {
    uint32_t white = part(FineClass::LaneMarking, Texture::Marking, srgb(225, 225, 220), 0.75f, kSnowable | kWettable);
    const float z = kRoadZ + 0.01f, w = 0.14f;
    auto line = [&](float y, float x0, float x1) {
      add_quad(s_, {x0, y - w / 2, z}, {x1, y - w / 2, z}, {x1, y + w / 2, z}, {x0, y + w / 2, z}, white);
    };
    auto dashed = [&](float y) {
      for (float x = -60; x < L_ + 10; x += 9)
        if (!in_gap(x, 0) && !in_gap(x + 3, 0)) line(y, x, x + 3);
    };
    auto solid = [&](float y) {
      for (auto [a, b] : segments()) line(y, std::max(a, -60.0f), std::min(b, L_ + 10));
    };
    const float lw = st_.lane_width;
    if (st_.lanes == 2) {
      dashed(0);
    } else {
      solid(-0.12f);
      solid(0.12f);
      for (int k = 1; k < st_.lanes / 2; ++k) {
        dashed(-k * lw);
        dashed(k * lw);
      }
    }
    const float edge = st_.lanes * lw / 2;
    solid(-edge);
    solid(edge);
    // Zebra crossings before each side street.
    for (auto [g0, g1] : gaps_) {
      float x0 = g0 - 4.5f;
      for (float y = -edge + 0.3f; y < edge - 0.3f; y += 1.0f)
        add_quad(s_, {x0, y, z}, {x0 + 3.2f, y, z}, {x0 + 3.2f, y + 0.5f, z}, {x0, y + 0.5f, z}, white);
    }
  }

  void sidewalk(int side, float a, float b) {
    uint32_t curb = part(FineClass::Curb, Texture::Concrete, srgb(175, 172, 165), 0.35f, kSnowable | kWettable);
    uint32_t paving = part(FineClass::Sidewalk, Texture::Paving, srgb(160, 155, 148), 0.3f, kSnowable | kWettable);
    s_.edit_part(paving).p[0] = U(0.4f, 0.8f);
    const float h = st_.curb_height;
    add_box(s_, (a + b) / 2, side * (W2_ + kCurbWidth / 2), 0, b - a, kCurbWidth, h, 0, curb);
    add_box(s_, (a + b) / 2, side * (y_pav0_ + st_.sidewalk_width / 2), 0, b - a, st_.sidewalk_width, h, 0, paving);
    if (st_.verge_width > 0) {  // grass strip between curb and paving (street trees stand on it)
      uint32_t verge = terrain_part();
      add_box(s_, (a + b) / 2, side * (y_sw0_ + st_.verge_width / 2), 0, b - a, st_.verge_width, h, 0, verge);
    }
    // Lawn strip beyond the sidewalk (buildings stand on it).
    float y0 = side * y_front_, y1 = side * (y_front_ + 70);
    add_quad(s_, {a, y0, kYardZ}, {b, y0, kYardZ}, {b, y1, kYardZ}, {a, y1, kYardZ}, yard_);
  }

  // ---------------------------------------------------------------- buildings and lots
  void lots(int side, float a, float b) {
    float x = a + U(0, 2);
    while (x < b - 4) {
      float w = std::min(U(st_.lot_min, st_.lot_max), b - x);
      if (w < 4) break;
      if (P(st_.open_lot_prob))
        open_lot(side, x, x + w);
      else
        building(side, x, x + w);
      x += w;
    }
  }

  void building(int side, float x0, float x1) {
    float gap = U(0, st_.building_gap);
    float bx0 = x0 + gap / 2, bx1 = x1 - gap / 2;
    if (bx1 - bx0 < 4) return;
    float d = U(st_.setback_min, st_.setback_max);
    float depth = U(10, 18);
    int floors = I(st_.floors_min, st_.floors_max);
    float height = 3.8f + (floors - 1) * st_.floor_height;
    const auto& pal = facade_palette(st_.palette);
    Part f;
    f.fine = FineClass::Building;
    f.texture = Texture::Facade;
    f.albedo = colour(pal[rng_.below(pal.size())], 0.08f, st_.saturation);
    f.albedo2 = srgb(55, 65, 80) * U(0.7f, 1.2f);
    f.reflectivity = U(0.25f, 0.4f);
    f.p[0] = U(2.4f, 3.4f);
    f.p[1] = st_.floor_height;
    f.p[2] = U(0.40f, 0.60f);
    f.p[3] = U(0.40f, 0.60f);
    f.origin = {bx0, 0, 0};
    f.seed = seed32();
    uint32_t facade = s_.add_part(f);
    bool gable = P(st_.gable_prob);
    Vec3 roof_col = gable ? (P(0.6f) ? colour({150, 65, 45}) : colour({70, 70, 75})) : colour({95, 95, 92});
    uint32_t roof = part(FineClass::Roof, Texture::Roof, roof_col, 0.25f, kSnowable | kWettable);
    float y0 = y_front_ + d;
    float cy = side * (y0 + depth / 2);
    add_box(s_, (bx0 + bx1) / 2, cy, 0, bx1 - bx0, depth, height, 0, facade, roof);
    if (gable) add_gable_roof(s_, (bx0 + bx1) / 2, cy, height, bx1 - bx0 + 0.3f, depth + 0.6f, U(2.0f, 4.0f), 0, roof);
    if (d > 1.5f) yard(side, bx0, bx1, y_front_, y0);
  }

  // A hedge, fence or nothing along the front of a yard or lot.
  void frontage(int side, float x0, float x1) {
    if (P(st_.hedge_prob))
      hedge(side, x0 + 0.3f, x1 - 0.3f, y_front_ + 0.6f);
    else if (P(st_.fence_prob))
      fence(side, x0 + 0.3f, x1 - 0.3f, y_front_ + 0.3f);
  }

  void hedge(int side, float x0, float x1, float y) {
    Part b;
    b.fine = FineClass::Bush;
    b.texture = Texture::Leaves;
    b.flags = kVegetation | kSnowable;
    b.albedo = Vec3(1, 1, 1) * U(0.75f, 1.0f);
    b.reflectivity = 0.5f;
    b.p[0] = 1.0f;  // evergreen (privet, yew)
    b.seed = seed32();
    uint32_t p = s_.add_part(b);
    add_box(s_, (x0 + x1) / 2, side * y, kYardZ, x1 - x0, U(0.7f, 1.1f), U(0.9f, 1.8f), 0, p);
  }

  void yard(int side, float x0, float x1, float y0, float y1) {
    frontage(side, x0, x1);
    int nb = P(st_.bush_prob) ? I(1, 3) : 0;
    for (int i = 0; i < nb; ++i) bush(U(x0 + 1, x1 - 1), side * U(y0 + 1.6f, std::max(y0 + 1.7f, y1 - 0.8f)));
    if (y1 - y0 > 4 && P(st_.yard_trees * 0.4f)) tree(U(x0 + 2, x1 - 2), side * U(y0 + 2, y1 - 1.5f), kYardZ);
  }

  void open_lot(int side, float x0, float x1) {
    frontage(side, x0, x1);
    int nt = poisson(st_.yard_trees);
    for (int i = 0; i < nt; ++i) tree(U(x0 + 1.5f, x1 - 1.5f), side * (y_front_ + U(2.5f, 14)), kYardZ);
    int nb = P(st_.bush_prob) ? I(1, 4) : 0;
    for (int i = 0; i < nb; ++i) bush(U(x0 + 1, x1 - 1), side * (y_front_ + U(1.2f, 8)));
    // Something behind: a low shed or the next row of houses, so the view ends in structure.
    if (P(0.6f)) {
      uint32_t back = part(FineClass::Building, Texture::Facade, colour(facade_palette(st_.palette)[0]), 0.3f);
      Part& p = s_.edit_part(back);
      p.p[0] = 3.0f, p.p[1] = st_.floor_height, p.p[2] = 0.5f, p.p[3] = 0.5f, p.origin = {x0, 0, 0};
      float depth = U(8, 12);
      add_box(s_, (x0 + x1) / 2, side * (y_front_ + 22 + depth / 2), 0, x1 - x0 - 1, depth,
              3.8f + I(0, 2) * st_.floor_height, 0, back,
              part(FineClass::Roof, Texture::Roof, colour({95, 95, 92}), 0.25f, kSnowable));
    }
  }

  void fence(int side, float x0, float x1, float y) {
    bool wood = P(0.5f);
    Vec3 c = wood ? colour({125, 90, 60}) : colour({60, 75, 65});
    uint32_t p = part(FineClass::Fence, wood ? Texture::Wood : Texture::Metal, c, 0.3f, kSnowable);
    float h = U(0.9f, 1.5f);
    float gate = U(x0 + 1.5f, x1 - 1.5f);
    for (float x = x0; x < x1 - 0.1f;) {
      float e = std::min(x + 2.5f, x1);
      if (!(gate > x && gate < e)) {
        add_box(s_, x, side * y, kYardZ, 0.08f, 0.08f, h, 0, p);
        if (wood && P(0.5f)) {  // board panel
          add_box(s_, (x + e) / 2, side * y, kYardZ + 0.1f, e - x, 0.04f, h - 0.15f, 0, p);
        } else {
          add_box(s_, (x + e) / 2, side * y, kYardZ + h * 0.35f, e - x, 0.05f, 0.06f, 0, p);
          add_box(s_, (x + e) / 2, side * y, kYardZ + h - 0.1f, e - x, 0.05f, 0.06f, 0, p);
        }
      }
      x = e;
    }
  }

  // ---------------------------------------------------------------- vegetation
  void tree(float x, float y, float z0) {
    bool conifer = P(st_.conifer_prob);
    float trunk_h = conifer ? U(0.8f, 1.5f) : U(2.0f, 3.8f);
    float r = conifer ? U(1.2f, 2.0f) : U(1.6f, 3.0f);
    if (season_.bare_trees && !conifer) r *= 0.75f;
    uint32_t bark = part(FineClass::Trunk, Texture::Bark, colour({85, 65, 50}), 0.3f);
    add_cylinder(s_, {x, y, z0}, {x, y, z0 + trunk_h + (conifer ? 0.5f : r * 0.5f)}, U(0.14f, 0.26f), 6, bark);
    Part leaves;
    leaves.fine = FineClass::Canopy;
    leaves.texture = Texture::Leaves;
    leaves.flags = kVegetation | kSnowable;
    leaves.albedo = Vec3(1, 1, 1) * U(0.8f, 1.2f);  // multiplies the season's foliage colour
    leaves.reflectivity = 0.5f;
    leaves.p[0] = conifer ? 1.0f : 0.0f;  // evergreen
    leaves.seed = seed32();
    uint32_t lp = s_.add_part(leaves);
    if (conifer) {
      float h = U(5, 9);
      add_cone(s_, {x, y, z0 + trunk_h}, r, h, 8, lp);
    } else {
      float zc = z0 + trunk_h + r * 0.75f;
      add_ellipsoid(s_, {x, y, zc}, {r, r, r * 0.85f}, lp, season_.bare_trees ? 0.3f : 0.18f, seed32());
      if (P(0.5f))
        add_ellipsoid(s_, {x + U(-0.8f, 0.8f) * r, y + U(-0.8f, 0.8f) * r, zc + U(-0.3f, 0.4f) * r},
                      Vec3(r, r, r * 0.8f) * U(0.5f, 0.75f), lp, 0.2f, seed32());
    }
  }

  void bush(float x, float y) {
    Part b;
    b.fine = FineClass::Bush;
    b.texture = Texture::Leaves;
    b.flags = kVegetation | kSnowable;
    b.albedo = Vec3(1, 1, 1) * U(0.7f, 1.1f);
    b.reflectivity = 0.5f;
    b.p[0] = P(0.4f) ? 1.0f : 0.0f;
    b.seed = seed32();
    uint32_t p = s_.add_part(b);
    float rx = U(0.5f, 1.3f), ry = U(0.5f, 1.3f), rz = U(0.45f, 0.9f);
    add_ellipsoid(s_, {x, y, kYardZ + rz * 0.7f}, {rx, ry, rz}, p, 0.2f, seed32());
  }

  // ---------------------------------------------------------------- street furniture
  void street_furniture(int side, float a, float b) {
    float x0 = std::max(a, -40.0f) + U(2, st_.lamp_spacing * 0.5f);
    std::vector<float> lamps;
    if (st_.lamp_spacing > 0) {
      float phase = side > 0 ? st_.lamp_spacing * 0.5f : 0;
      for (float x = x0 + phase; x < b - 2; x += st_.lamp_spacing * U(0.85f, 1.15f)) {
        lamp_post(side, x);
        lamps.push_back(x);
        if (P(st_.sign_prob)) {
          float xs = x + U(3, 6) * (P(0.5f) ? 1 : -1);
          if (xs > a + 1 && xs < b - 1) sign(side, xs);
        }
      }
    }
    if (st_.tree_spacing > 0) {
      for (float x = std::max(a, -40.0f) + U(2, 6); x < b - 2; x += st_.tree_spacing * U(0.8f, 1.2f)) {
        bool near_lamp = false;
        for (float l : lamps) near_lamp |= std::fabs(l - x) < 2.5f;
        float y = st_.verge_width > 1.0f ? y_sw0_ + st_.verge_width / 2 : y_sw0_ + 0.9f;
        if (!near_lamp && P(st_.tree_prob)) tree(x, side * y, st_.curb_height);
      }
    }
  }

  void lamp_post(int side, float x) {
    uint32_t metal = part(FineClass::Pole, Texture::Metal, colour({110, 112, 115}), 0.4f, kSnowable);
    const float y = side * (W2_ + 0.55f), h = U(7.0f, 8.5f), arm = 1.8f;
    add_cylinder(s_, {x, y, 0}, {x, y, h}, 0.09f, 6, metal);
    add_box(s_, x, y - side * arm / 2, h - 0.15f, 0.1f, arm, 0.1f, 0, metal);
    uint32_t head = part(FineClass::Pole, Texture::LampHead, colour({70, 70, 72}), 0.4f);
    add_box(s_, x, y - side * arm, h - 0.35f, 0.6f, 0.3f, 0.25f, 0, head);
    s_.add_lamp({{x, y - side * arm, h - 0.45f}, srgb(255, 214, 160)});
  }

  void sign(int side, float x) {
    uint32_t metal = part(FineClass::Pole, Texture::Metal, colour({150, 152, 155}), 0.4f);
    const float y = side * (W2_ + 0.6f), h = U(2.0f, 2.4f);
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
    const float xf = x + (side < 0 ? -0.05f : 0.05f);  // face towards the oncoming traffic of its side
    s_.edit_part(face).p[0] = side < 0 ? -1.0f : 1.0f;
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

  void traffic_light(float x, float y, float facing) {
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

  void intersection(float g0, float g1) {
    // Side-street pavement on both sides, traffic lights at the near corners.
    for (int side : {-1, 1}) {
      float y0 = side * W2_, y1 = side * 220.0f;
      add_quad(s_, {g0, y0, kRoadZ}, {g1, y0, kRoadZ}, {g1, y1, kRoadZ}, {g0, y1, kRoadZ}, asphalt_);
    }
    traffic_light(g0 - 1.0f, -(W2_ + 0.7f), 0);
    traffic_light(g1 + 1.0f, W2_ + 0.7f, kPi);
  }

  void far_end() {
    // A cross street at x in [L, L + 12] and a closed row of buildings beyond it.
    add_quad(s_, {L_, -220, kRoadZ}, {L_ + 12, -220, kRoadZ}, {L_ + 12, 220, kRoadZ}, {L_, 220, kRoadZ}, asphalt_);
    uint32_t paving = part(FineClass::Sidewalk, Texture::Paving, srgb(160, 155, 148), 0.3f, kSnowable | kWettable);
    s_.edit_part(paving).p[0] = 0.6f;
    add_box(s_, L_ + 14, 0, 0, 4, 440, st_.curb_height, 0, paving);
    const auto& pal = facade_palette(st_.palette);
    for (float y = -120; y < 120;) {
      float w = U(st_.lot_min, st_.lot_max) + 4;
      Part f;
      f.fine = FineClass::Building;
      f.texture = Texture::Facade;
      f.albedo = colour(pal[rng_.below(pal.size())], 0.08f, st_.saturation);
      f.albedo2 = srgb(55, 65, 80);
      f.reflectivity = 0.3f;
      f.p[0] = U(2.4f, 3.4f), f.p[1] = st_.floor_height, f.p[2] = U(0.4f, 0.6f), f.p[3] = U(0.4f, 0.6f);
      f.origin = {0, y, 0};
      f.seed = seed32();
      uint32_t facade = s_.add_part(f);
      float height = 3.8f + I(st_.floors_min, st_.floors_max + 1) * st_.floor_height;
      add_box(s_, L_ + 16 + 7, y + w / 2, 0, 14, w, height, 0, facade,
              part(FineClass::Roof, Texture::Roof, colour({95, 95, 92}), 0.25f, kSnowable));
      y += w;
    }
  }

  // ---------------------------------------------------------------- road users
  void car(float x, float y, float yaw) {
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

  void parked_cars(int side, float a, float b) {
    if (st_.parking_width <= 0) return;
    const float y = side * (W2_ - st_.parking_width / 2 - 0.05f);
    for (float x = std::max(a, -40.0f) + U(0, 3); x < b - 3; x += U(5.8f, 7.0f))
      if (!in_gap(x, 6) && P(st_.parked_car_prob)) car(x, y + U(-0.1f, 0.1f), side < 0 ? U(-0.03f, 0.03f) : kPi);
  }

  std::vector<std::pair<float, float>> lanes() const {  // (centre y, yaw) of each driving lane
    std::vector<std::pair<float, float>> v;
    const int half = st_.lanes / 2;
    for (int k = 0; k < half; ++k) {
      v.push_back({-(k + 0.5f) * st_.lane_width, 0.0f});
      v.push_back({(k + 0.5f) * st_.lane_width, kPi});
    }
    return v;
  }

  void traffic() {
    int n = static_cast<int>(std::round(st_.traffic_cars * L_ / 100.0f));
    auto ln = lanes();
    std::vector<std::pair<float, float>> placed;
    for (int i = 0; i < n * 3 && static_cast<int>(placed.size()) < n; ++i) {
      auto [y, yaw] = ln[rng_.below(ln.size())];
      float x = U(-20, L_ - 5);
      if (in_ego_corridor(x, y, 3)) continue;
      bool clash = false;
      for (auto [px, py] : placed) clash |= std::fabs(px - x) < 9 && std::fabs(py - y) < 1;
      if (clash) continue;
      placed.push_back({x, y});
      car(x, y + U(-0.3f, 0.3f), yaw + U(-0.03f, 0.03f));
    }
    // Traffic ahead in the ego lane, beyond the driven range.
    for (float x = street_.ego_x_end + U(15, 25); x < L_ - 5; x += U(9, 16))
      if (P(0.6f)) car(x, street_.ego_y + U(-0.2f, 0.2f), U(-0.03f, 0.03f));
  }

  void person(float x, float y, float yaw, FineClass cls, float z0, bool seated = false) {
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

  void pedestrians() {
    int n = static_cast<int>(std::round(st_.persons * L_ / 100.0f));
    for (int i = 0; i < n; ++i) {
      int side = P(0.5f) ? 1 : -1;
      float x = U(-10, L_ - 5);
      if (P(0.15f) && !gaps_.empty()) {  // on a crossing
        auto g = gaps_[rng_.below(gaps_.size())];
        x = g.first - U(2, 4);
        float y = U(-W2_, W2_);
        if (in_ego_corridor(x, y, 1)) continue;
        person(x, y, P(0.5f) ? kPi / 2 : -kPi / 2, FineClass::Person, kRoadZ);
        continue;
      }
      if (in_gap(x, 1)) continue;
      float y = side * U(y_pav0_ + 0.4f, y_front_ - 0.3f);
      float yaw = P(0.7f) ? (P(0.5f) ? 0 : kPi) + U(-0.3f, 0.3f) : U(-kPi, kPi);
      person(x, y, yaw, FineClass::Person, st_.curb_height);
      if (P(0.3f)) person(x + U(0.5f, 1.0f), y + side * U(-0.6f, 0.6f), yaw, FineClass::Person, st_.curb_height);
    }
  }

  // A bicycle standing at height `lift` (0 on the road, the curb height on a sidewalk), with or
  // without a rider (SemanticKITTI labels a rider "bicyclist", counted as bike).
  void bicycle(float x, float y, float yaw, float lift, bool rider) {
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

  void bikes() {
    int n = static_cast<int>(std::round(st_.bikes * L_ / 100.0f));
    for (int i = 0; i < n; ++i) {
      float x = U(-10, L_ - 5);
      if (in_gap(x, 2)) continue;
      if (P(0.45f)) {  // ridden, at the right edge of the carriageway (or oncoming on the left)
        int side = P(0.6f) ? -1 : 1;
        float y = side * (st_.lanes * st_.lane_width / 2 - 0.6f);
        if (in_ego_corridor(x, y, 1)) continue;
        bicycle(x, y, side < 0 ? 0 : kPi, kRoadZ, true);
      } else {  // parked at the back of the sidewalk
        int side = P(0.5f) ? 1 : -1;
        bicycle(x, side * (y_front_ - 0.35f), P(0.5f) ? 0 : kPi, st_.curb_height, false);
      }
    }
  }

  void objects() {
    int n = static_cast<int>(std::round(st_.objects * L_ / 100.0f));
    for (int i = 0; i < n; ++i) {
      float x = U(-10, L_ - 5);
      if (in_gap(x, 1)) continue;
      int side = P(0.5f) ? 1 : -1;
      if (P(0.6f)) {  // bin at the back of the sidewalk
        Rgb bc = P(0.4f) ? Rgb{40, 90, 50} : (P(0.5f) ? Rgb{60, 60, 65} : Rgb{40, 70, 140});
        uint32_t p = part(FineClass::Bin, Texture::Plain, colour(bc), 0.3f, kSnowable);
        add_box(s_, x, side * (y_front_ - 0.45f), st_.curb_height, 0.6f, 0.6f, U(0.9f, 1.15f), U(-0.2f, 0.2f), p);
      } else {  // a few cones at the road edge
        float y = side * (W2_ - 0.4f);
        if (in_ego_corridor(x, y, 3)) continue;
        uint32_t p = part(FineClass::Cone, Texture::Stripes, srgb(235, 90, 20), 0.6f, 0, srgb(240, 240, 240));
        int k = I(2, 5);
        for (int j = 0; j < k; ++j) {
          Vec3 b(x + j * U(1.2f, 2.0f), y, kRoadZ);
          add_box(s_, b.x, b.y, b.z, 0.38f, 0.38f, 0.04f, 0, p);
          add_cone(s_, b + Vec3(0, 0, 0.04f), 0.16f, 0.68f, 8, p);
        }
      }
    }
  }

  Scene& s_;
  const SceneStyle& st_;
  const Season& season_;
  Rng rng_;
  float L_;
  float W2_ = 0, y_sw0_ = 0, y_pav0_ = 0, y_front_ = 0;
  uint32_t asphalt_ = 0, yard_ = 0;
  std::vector<std::pair<float, float>> gaps_;
  Street street_;
};

}  // namespace

Street build_street(Scene& scene, const SceneStyle& style, const Season& season, uint64_t seed, float length) {
  COMAC_CHECK(length >= 100, "street: length ", length, " m, at least 100");
  Builder b(scene, style, season, seed, length);
  return b.build(0.0f, length - kStreetLookahead);
}

}  // namespace comac::data::sim
