#include "comac/data/sim/style.h"

#include "tensor/error.h"

namespace comac::data::sim {

SceneStyle scene_style(const std::string& name) {
  SceneStyle s;
  s.name = name;
  if (name == "kitti") return s;
  if (name == "city") {
    s.lanes = 4, s.lane_width = 3.5f, s.parking_width = 2.3f, s.verge_width = 0, s.sidewalk_width = 4.0f;
    s.hedge_prob = 0.1f;
    s.lot_min = 14, s.lot_max = 30, s.open_lot_prob = 0.05f, s.building_gap = 0, s.setback_max = 0.5f;
    s.floors_min = 5, s.floors_max = 12, s.floor_height = 3.4f, s.gable_prob = 0;
    s.tree_spacing = 16, s.tree_prob = 0.5f, s.yard_trees = 0.3f, s.conifer_prob = 0, s.bush_prob = 0.2f;
    s.fence_prob = 0.2f, s.parked_car_prob = 0.7f, s.traffic_cars = 9, s.persons = 10, s.bikes = 2;
    s.lamp_spacing = 25, s.sign_prob = 0.6f, s.objects = 6, s.intersection_spacing = 60;
    s.palette = 3, s.texture_detail = 0.45f, s.saturation = 1.25f;
    return s;
  }
  if (name == "oldtown") {
    s.lanes = 2, s.lane_width = 3.0f, s.parking_width = 0, s.verge_width = 0, s.sidewalk_width = 2.2f;
    s.hedge_prob = 0.1f;
    s.lot_min = 6, s.lot_max = 11, s.open_lot_prob = 0.06f, s.building_gap = 0, s.setback_max = 0;
    s.floors_min = 3, s.floors_max = 5, s.floor_height = 3.2f, s.gable_prob = 0.85f;
    s.tree_spacing = 0, s.yard_trees = 0.5f, s.bush_prob = 0.2f, s.fence_prob = 0.3f;
    s.parked_car_prob = 0, s.traffic_cars = 3, s.persons = 12, s.bikes = 4, s.lamp_spacing = 20;
    s.sign_prob = 0.5f, s.objects = 5, s.intersection_spacing = 55;
    s.palette = 4, s.texture_detail = 0.5f, s.saturation = 1.2f;
    return s;
  }
  if (name == "town") {
    s.lanes = 2, s.lane_width = 3.4f, s.parking_width = 0, s.verge_width = 0, s.sidewalk_width = 2.5f;
    s.hedge_prob = 0.3f;
    s.lot_min = 12, s.lot_max = 24, s.open_lot_prob = 0.45f, s.building_gap = 4, s.setback_min = 2,
    s.setback_max = 7;
    s.floors_min = 1, s.floors_max = 3, s.gable_prob = 0.6f, s.tree_spacing = 14, s.tree_prob = 0.6f;
    s.yard_trees = 2.0f, s.conifer_prob = 0.35f, s.bush_prob = 0.8f, s.fence_prob = 0.75f;
    s.parked_car_prob = 0, s.traffic_cars = 3, s.persons = 3, s.bikes = 1.5f, s.lamp_spacing = 35;
    s.sign_prob = 0.5f, s.objects = 3, s.intersection_spacing = 90;
    s.palette = 3, s.texture_detail = 0.5f, s.saturation = 1.2f;
    return s;
  }
  if (name == "suburb") {
    s.lanes = 2, s.lane_width = 3.7f, s.parking_width = 2.4f, s.verge_width = 2.0f, s.sidewalk_width = 1.6f;
    s.hedge_prob = 0.25f;
    s.lot_min = 16, s.lot_max = 26, s.open_lot_prob = 0.25f, s.building_gap = 6, s.setback_min = 5,
    s.setback_max = 10;
    s.floors_min = 1, s.floors_max = 2, s.gable_prob = 0.7f, s.tree_spacing = 18, s.tree_prob = 0.5f;
    s.yard_trees = 1.5f, s.conifer_prob = 0.3f, s.bush_prob = 0.7f, s.fence_prob = 0.3f;
    s.parked_car_prob = 0.3f, s.traffic_cars = 4, s.persons = 2, s.bikes = 0.8f, s.lamp_spacing = 40;
    s.sign_prob = 0.4f, s.objects = 3, s.intersection_spacing = 100, s.palette = 2;
    return s;
  }
  if (name == "phoenix") {
    s.lanes = 4, s.lane_width = 3.7f, s.parking_width = 0, s.verge_width = 0, s.sidewalk_width = 2.0f;
    s.hedge_prob = 0.05f;
    s.lot_min = 20, s.lot_max = 40, s.open_lot_prob = 0.35f, s.building_gap = 8, s.setback_min = 4,
    s.setback_max = 14;
    s.floors_min = 1, s.floors_max = 2, s.floor_height = 3.6f, s.gable_prob = 0.1f;
    s.tree_spacing = 25, s.tree_prob = 0.4f, s.yard_trees = 0.6f, s.conifer_prob = 0, s.bush_prob = 0.6f;
    s.fence_prob = 0.4f, s.parked_car_prob = 0, s.traffic_cars = 7, s.persons = 1.5f, s.bikes = 0.5f;
    s.lamp_spacing = 40, s.sign_prob = 0.5f, s.objects = 2, s.intersection_spacing = 120;
    s.palette = 2, s.sand = 1.0f;
    return s;
  }
  if (name == "sf") {
    s.lanes = 2, s.lane_width = 3.2f, s.parking_width = 2.3f, s.verge_width = 0, s.sidewalk_width = 3.2f;
    s.hedge_prob = 0.05f;
    s.lot_min = 7, s.lot_max = 11, s.open_lot_prob = 0.03f, s.building_gap = 0, s.setback_max = 0.3f;
    s.floors_min = 3, s.floors_max = 5, s.floor_height = 3.3f, s.gable_prob = 0.1f;
    s.tree_spacing = 10, s.tree_prob = 0.45f, s.yard_trees = 0.2f, s.bush_prob = 0.2f, s.fence_prob = 0.1f;
    s.parked_car_prob = 0.85f, s.traffic_cars = 5, s.persons = 12, s.bikes = 3, s.lamp_spacing = 25;
    s.sign_prob = 0.6f, s.objects = 6, s.intersection_spacing = 80, s.palette = 4;
    return s;
  }
  std::string known;
  for (auto& n : scene_style_names()) known += (known.empty() ? "" : ", ") + n;
  throw Error(str("unknown scene style '", name, "' (known: ", known, ")"));
}

std::vector<std::string> scene_style_names() { return {"kitti", "city", "oldtown", "town", "suburb", "phoenix", "sf"}; }

}  // namespace comac::data::sim
