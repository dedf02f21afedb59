// SceneStyle: what kind of place a generated street is (the "place" part of a domain shift):
// road width, building density and height, vegetation, traffic, palette, texture detail.
//
//   style     looks like                                     used by
//   kitti     Karlsruhe suburb: 2 lanes with parking, 3-4 storey houses, many trees, parked cars
//                                                                    sim-kitti (source)
//   city      big-city avenue: 4 lanes, tall terraced blocks, few trees, much traffic   s2s 01, 05
//   oldtown   old European town: narrow street, colourful gabled houses, no parking  s2s 02
//   town      small town: 2 lanes, low houses, gardens and fences, vegetation        s2s 04
//   suburb    US suburb: wide 2-lane street, detached houses in lawns, few pedestrians s2w D-O, DD, N
//   phoenix   sun-belt arterial: 4 lanes, 1-2 storey boxes, gravel and palm-less shrubs s2w D-P
//   sf        dense hilly-city look: tall narrow terraced houses, parked cars, many people s2w D-S
#pragma once
#include <string>
#include <vector>

#include "comac/data/sim/vec.h"

namespace comac::data::sim {

struct SceneStyle {
  std::string name = "kitti";
  int lanes = 2;                  // driving lanes, both directions together
  float lane_width = 3.3f;        // m
  float parking_width = 2.2f;     // parking strip on each side (0 = none)
  float verge_width = 1.6f;       // grass strip between curb and sidewalk (0 = none)
  float sidewalk_width = 2.2f;
  float curb_height = 0.15f;
  float lot_min = 9, lot_max = 20;       // lot width along the street (m)
  float open_lot_prob = 0.35f;           // lots without a building (lawn, trees, fence)
  float building_gap = 1.5f;             // max gap between neighbouring buildings (0 = terraced)
  float setback_min = 0, setback_max = 4;  // front yard depth (m)
  int floors_min = 2, floors_max = 4;
  float floor_height = 3.1f;
  float gable_prob = 0.45f;              // pitched roofs
  float tree_spacing = 10;               // street trees along the curb (0 = none)
  float tree_prob = 0.8f;
  float yard_trees = 1.2f;               // trees per open lot / deep yard
  float conifer_prob = 0.15f;
  float bush_prob = 0.6f;
  float hedge_prob = 0.45f;              // hedge along a yard or open lot
  float fence_prob = 0.55f;              // else a fence
  float parked_car_prob = 0.4f;          // per 6 m slot of the parking strip
  float traffic_cars = 3;                // cars per 100 m in the oncoming / other lanes
  float persons = 5;                     // per 100 m
  float bikes = 2.5f;                    // per 100 m (parked or ridden)
  float lamp_spacing = 30;               // street lights (m)
  float sign_prob = 0.5f;                // a traffic sign beside a street light slot
  float objects = 4;                     // bins and cones per 100 m
  float intersection_spacing = 75;       // side streets (0 = none)
  int palette = 0;                       // facade palette: 0 pastel, 1 city, 2 desert, 3 saturated, 4 painted
  float sand = 0;                        // 0..1 terrain looks like gravel / sand instead of grass
  float texture_detail = 1.0f;           // amplitude of procedural texture noise (synthetic looks: < 1)
  float saturation = 1.0f;               // colour saturation of the place's palette
};

// A named preset (see the table above); an unknown name is a comac::Error listing them.
SceneStyle scene_style(const std::string& name);
std::vector<std::string> scene_style_names();

}  // namespace comac::data::sim
