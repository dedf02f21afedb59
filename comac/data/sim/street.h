// The procedural street: from a seed and a SceneStyle, a straight street along +x with road,
// lane markings and crossings, curbs, sidewalks, lawns, buildings, trees, bushes, fences,
// street lights, signs, traffic lights, parked and oncoming cars, bikes, persons, bins and
// cones. The ego lane is kept free over the driven range; a T-junction with a row of
// buildings closes the far end so the camera never looks into the void.
#pragma once
#include <cstdint>

#include "comac/data/sim/conditions.h"
#include "comac/data/sim/scene.h"
#include "comac/data/sim/style.h"

namespace comac::data::sim {

struct Street {
  float length = 0;     // the street runs over x in [0, length], the T-junction beyond
  float road_half = 0;  // curb faces at |y| = road_half
  float ego_y = 0;      // centre of the ego lane
  float ego_x_begin = 0, ego_x_end = 0;  // the driven range (kept free of obstacles)
};

// The street beyond the last frame: the view ahead stays filled with street.
inline constexpr float kStreetLookahead = 75.0f;

// Adds the street to `scene` (not committed). The ego lane is kept free over
// [0, length - kStreetLookahead], the driven range; traffic ahead in the ego lane stands beyond.
// The scene depends on (style, season, seed, length) only, so sequences of any frame count up to
// the length give the same street.
Street build_street(Scene& scene, const SceneStyle& style, const Season& season, uint64_t seed, float length);

}  // namespace comac::data::sim
