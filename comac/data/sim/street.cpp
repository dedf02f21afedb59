#include "comac/data/sim/street.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "comac/data/sim/props.h"
#include "comac/data/sim/shapes.h"
#include "tensor/error.h"

namespace comac::data::sim {

namespace {

constexpr float kCurbWidth = 0.25f;
constexpr float kRoadZ = 0.0f;      // carriageway surface
constexpr float kGroundZ = -0.02f;  // base terrain, below everything else
constexpr float kYardZ = 0.10f;     // lawns beside the sidewalk

// Every random draw is its own statement (or in a braced list, which C++ orders): the order of
// evaluation of function arguments is unspecified, and the street must not depend on the compiler.
class Builder : public Props {
 public:
  Builder(Scene& s, const SceneStyle& st, const Season& season, uint64_t seed, float length)
      : Props(s, st, season, seed), L_(length) {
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
      hedge(x0 + 0.3f, x1 - 0.3f, side * (y_front_ + 0.6f), kYardZ);
    else if (P(st_.fence_prob))
      fence(x0 + 0.3f, x1 - 0.3f, side * (y_front_ + 0.3f), kYardZ);
  }

  void yard(int side, float x0, float x1, float y0, float y1) {
    frontage(side, x0, x1);
    int nb = P(st_.bush_prob) ? I(1, 3) : 0;
    for (int i = 0; i < nb; ++i) {
      const float bx = U(x0 + 1, x1 - 1), by = U(y0 + 1.6f, std::max(y0 + 1.7f, y1 - 0.8f));
      bush(bx, side * by, kYardZ);
    }
    if (y1 - y0 > 4 && P(st_.yard_trees * 0.4f)) {
      const float tx = U(x0 + 2, x1 - 2), ty = U(y0 + 2, y1 - 1.5f);
      tree(tx, side * ty, kYardZ);
    }
  }

  void open_lot(int side, float x0, float x1) {
    frontage(side, x0, x1);
    int nt = poisson(st_.yard_trees);
    for (int i = 0; i < nt; ++i) {
      const float tx = U(x0 + 1.5f, x1 - 1.5f), ty = y_front_ + U(2.5f, 14);
      tree(tx, side * ty, kYardZ);
    }
    int nb = P(st_.bush_prob) ? I(1, 4) : 0;
    for (int i = 0; i < nb; ++i) {
      const float bx = U(x0 + 1, x1 - 1), by = y_front_ + U(1.2f, 8);
      bush(bx, side * by, kYardZ);
    }
    // Something behind: a low shed or the next row of houses, so the view ends in structure.
    if (P(0.6f)) {
      uint32_t back = part(FineClass::Building, Texture::Facade, colour(facade_palette(st_.palette)[0]), 0.3f);
      Part& p = s_.edit_part(back);
      p.p[0] = 3.0f, p.p[1] = st_.floor_height, p.p[2] = 0.5f, p.p[3] = 0.5f, p.origin = {x0, 0, 0};
      const float depth = U(8, 12);
      const float height = 3.8f + I(0, 2) * st_.floor_height;
      const uint32_t roof = part(FineClass::Roof, Texture::Roof, colour({95, 95, 92}), 0.25f, kSnowable);
      add_box(s_, (x0 + x1) / 2, side * (y_front_ + 22 + depth / 2), 0, x1 - x0 - 1, depth, height, 0, back, roof);
    }
  }

  // ---------------------------------------------------------------- street furniture
  void street_furniture(int side, float a, float b) {
    float x0 = std::max(a, -40.0f) + U(2, st_.lamp_spacing * 0.5f);
    std::vector<float> lamps;
    if (st_.lamp_spacing > 0) {
      float phase = side > 0 ? st_.lamp_spacing * 0.5f : 0;
      for (float x = x0 + phase; x < b - 2; x += st_.lamp_spacing * U(0.85f, 1.15f)) {
        lamp_post(x, side * (W2_ + 0.55f), -side * 1.8f);
        lamps.push_back(x);
        if (P(st_.sign_prob)) {
          const float offset = U(3, 6);
          const float xs = x + (P(0.5f) ? offset : -offset);
          if (xs > a + 1 && xs < b - 1) sign(xs, side * (W2_ + 0.6f), side < 0 ? -1.0f : 1.0f);  // faces its side's traffic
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
  void parked_cars(int side, float a, float b) {
    if (st_.parking_width <= 0) return;
    const float y = side * (W2_ - st_.parking_width / 2 - 0.05f);
    for (float x = std::max(a, -40.0f) + U(0, 3); x < b - 3; x += U(5.8f, 7.0f))
      if (!in_gap(x, 6) && P(st_.parked_car_prob)) {
        const float dy = U(-0.1f, 0.1f);
        const float yaw = side < 0 ? U(-0.03f, 0.03f) : kPi;
        car(x, y + dy, yaw);
      }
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
      const float dy = U(-0.3f, 0.3f), dyaw = U(-0.03f, 0.03f);
      car(x, y + dy, yaw + dyaw);
    }
    // Traffic ahead in the ego lane, beyond the driven range.
    for (float x = street_.ego_x_end + U(15, 25); x < L_ - 5; x += U(9, 16))
      if (P(0.6f)) {
        const float dy = U(-0.2f, 0.2f), yaw = U(-0.03f, 0.03f);
        car(x, street_.ego_y + dy, yaw);
      }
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
      float yaw;
      if (P(0.7f)) {  // walking along the street
        const float dir = P(0.5f) ? 0 : kPi;
        yaw = dir + U(-0.3f, 0.3f);
      } else {
        yaw = U(-kPi, kPi);
      }
      person(x, y, yaw, FineClass::Person, st_.curb_height);
      if (P(0.3f)) {  // in company
        const float dx = U(0.5f, 1.0f), dy = U(-0.6f, 0.6f);
        person(x + dx, y + side * dy, yaw, FineClass::Person, st_.curb_height);
      }
    }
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
      if (P(0.6f)) {
        bin(x, side * (y_front_ - 0.45f), st_.curb_height);  // at the back of the sidewalk
      } else {
        float y = side * (W2_ - 0.4f);  // a few cones at the road edge
        if (in_ego_corridor(x, y, 3)) continue;
        cones(x, y, kRoadZ);
      }
    }
  }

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
