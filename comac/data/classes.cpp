#include "comac/data/classes.h"

#include <cstring>
#include <initializer_list>

#include "comac/data/frame.h"
#include "tensor/error.h"

namespace comac::data {

namespace {

// SemanticKITTI's colour map (config/semantic-kitti.yaml, given there as BGR), here RGB.
constexpr Rgb8 kCar{100, 150, 245}, kBike{100, 230, 245}, kPerson{255, 30, 30}, kRoad{255, 0, 255},
    kSidewalk{75, 0, 75}, kBuilding{255, 200, 0}, kNature{0, 175, 0}, kPole{255, 240, 150},
    kFence{255, 120, 50}, kTrunk{135, 60, 0}, kSign{255, 0, 0}, kOther{50, 255, 255};

struct Row {
  const char* name;
  Rgb8 colour;
  std::initializer_list<uint32_t> raw;  // SemanticKITTI ids of the class (first = canonical)
};

ClassSet build(const char* name, std::initializer_list<Row> rows) {
  ClassSet s;
  s.name = name;
  s.from_raw.fill(kIgnore);
  int i = 0;
  for (const Row& r : rows) {
    s.names[i] = r.name;
    s.palette[i] = r.colour;
    s.canonical[i] = *r.raw.begin();
    for (uint32_t id : r.raw) s.from_raw[id] = i;
    ++i;
  }
  return s;
}

}  // namespace

// Appendix table "Class mapping of the benchmark SemanticKITTI-to-Synthia".
const ClassSet& s2s_classes() {
  static const ClassSet s = build("s2s", {
      {"car", kCar, {10, 252, 18, 258}},
      {"bike", kBike, {11, 15, 31, 32, 253, 255}},
      {"person", kPerson, {30, 254}},
      {"road", kRoad, {40, 60, 44}},
      {"sidewalk", kSidewalk, {48}},
      {"building", kBuilding, {50}},
      {"nature", kNature, {70, 71, 72}},
      {"poles", kPole, {80}},
      {"fence", kFence, {51}},
      {"traffic-sign", kSign, {81}},
      {"other-objects", kOther, {99}},
  });
  return s;
}

// Appendix table "Class mapping of the benchmark SemanticKITTI-to-Waymo" (fence 51 ignored).
const ClassSet& s2w_classes() {
  static const ClassSet s = build("s2w", {
      {"car", kCar, {10, 252, 18, 258}},
      {"bike", kBike, {11, 15, 31, 32, 253, 255}},
      {"person", kPerson, {30, 254}},
      {"road", kRoad, {40, 60, 44}},
      {"sidewalk", kSidewalk, {48}},
      {"building", kBuilding, {50}},
      {"nature", kNature, {70, 72}},
      {"poles", kPole, {80}},
      {"trunk", kTrunk, {71}},
      {"traffic-sign", kSign, {81}},
      {"other-objects", kOther, {99}},
  });
  return s;
}

const ClassSet& class_set(const std::string& name) {
  if (name == "s2s") return s2s_classes();
  if (name == "s2w") return s2w_classes();
  throw Error(str("unknown class set '", name, "' (known: s2s, s2w)"));
}

int32_t ClassSet::index_of(const std::string& class_name) const {
  for (int i = 0; i < kNumClasses; ++i)
    if (class_name == names[i]) return i;
  return -1;
}

namespace {
struct FineInfo {
  const char* name;
  uint32_t raw;
};
// Raw ids: 0 unlabelled, 10 car, 11 bicycle, 18 truck, 30 person, 40 road, 48 sidewalk,
// 31 bicyclist, 50 building, 51 fence, 60 lane-marking, 70 vegetation, 71 trunk, 72 terrain, 80 pole,
// 81 traffic-sign, 99 other-object.
constexpr FineInfo kFine[kNumFineClasses] = {
    {"sky", 0},        {"road", 40},         {"lane-marking", 60}, {"sidewalk", 48}, {"curb", 48},
    {"building", 50},  {"roof", 50},         {"fence", 51},        {"trunk", 71},    {"canopy", 70},
    {"bush", 70},      {"grass", 72},        {"pole", 80},         {"traffic-sign", 81},
    {"traffic-light", 99}, {"bin", 99},      {"cone", 99},         {"car", 10},      {"truck", 18},
    {"bicycle", 11},   {"bicyclist", 31},    {"person", 30},
};
}  // namespace

const char* fine_class_name(FineClass c) {
  int i = static_cast<int>(c);
  COMAC_CHECK(i >= 0 && i < kNumFineClasses, "fine class ", i, " out of range");
  return kFine[i].name;
}

uint32_t fine_class_raw_id(FineClass c) {
  int i = static_cast<int>(c);
  COMAC_CHECK(i >= 0 && i < kNumFineClasses, "fine class ", i, " out of range");
  return kFine[i].raw;
}

}  // namespace comac::data
