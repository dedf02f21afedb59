// Props: the objects of a street, each a few primitives with per-object variation drawn from
// one Rng: vegetation (trees, bushes, hedges), fences, street lights, signs, traffic lights,
// cars, persons, bicycles, bins, cones. Positions are world coordinates (x along the street,
// y to the left, z up); the street layout (street.cpp) decides where they stand.
#pragma once
#include <cstdint>
#include <vector>

#include "comac/data/sim/conditions.h"
#include "comac/data/sim/scene.h"
#include "comac/data/sim/style.h"
#include "tensor/random.h"

namespace comac::data::sim {

struct Rgb {
  int r, g, b;
};
const std::vector<Rgb>& facade_palette(int palette);
const std::vector<Rgb>& car_palette();
const std::vector<Rgb>& cloth_palette();

class Props {
 public:
  Props(Scene& scene, const SceneStyle& style, const Season& season, uint64_t seed)
      : s_(scene), st_(style), season_(season), rng_(seed) {}

  void tree(float x, float y, float z0);
  void bush(float x, float y, float z);
  void hedge(float x0, float x1, float y, float z);  // along x
  void fence(float x0, float x1, float y, float z);  // along x, with a gate
  // A street light; `arm`: signed lateral reach of the head over the road.
  void lamp_post(float x, float y, float arm);
  // A sign on a pole; `facing` = +1 / -1: the face looks along +x / -x.
  void sign(float x, float y, float facing);
  void traffic_light(float x, float y, float facing_yaw);
  void car(float x, float y, float yaw);  // sedan, hatchback, SUV, van or box truck
  void person(float x, float y, float yaw, FineClass cls, float z0, bool seated = false);
  // A bicycle standing at height `lift` (0 on the road, the curb height on a sidewalk), with or
  // without a rider (SemanticKITTI labels a rider "bicyclist", counted as bike).
  void bicycle(float x, float y, float yaw, float lift, bool rider);
  void bin(float x, float y, float z);
  void cones(float x, float y, float z);  // a short row along x

 protected:
  float U(float a, float b) { return rng_.uniform(a, b); }
  bool P(float p) { return rng_.uniform() < p; }
  int I(int a, int b) { return a + static_cast<int>(rng_.below(static_cast<uint64_t>(b - a + 1))); }
  uint32_t seed32() { return static_cast<uint32_t>(rng_.next_u64()); }
  int poisson(float mean);
  Vec3 colour(const Rgb& c, float jitter = 0.06f, float saturation = 1.0f);
  uint32_t part(FineClass f, Texture t, Vec3 albedo, float refl, uint8_t flags = 0, Vec3 albedo2 = {});
  // Leaves: the season's foliage colour times `shade`.
  uint32_t foliage_part(FineClass fine, float shade, bool evergreen);

  Scene& s_;
  const SceneStyle& st_;
  const Season& season_;
  Rng rng_;
};

}  // namespace comac::data::sim
