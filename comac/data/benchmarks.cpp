// The built-in streams, in the stream-config text format (stream_config.h). `comac sim
// --print-config NAME` prints one; edit it and pass it back with --config FILE.
#include <map>

#include "comac/data/stream_config.h"
#include "tensor/error.h"

namespace comac::data {

namespace {

// Source domain (the SemanticKITTI analogue): day, summer, HDL-64E-like LiDAR, the full KITTI
// camera (1241 x 376 at half size: 620 x 188) so that training can take xMUDA's random bottom
// crops (crop.h: 480 x 302 at full size, 240 x 151 at half size); Karlsruhe-like suburb; the
// sun's position varies per sequence.
const char* kSimKittiTrain = R"(# sim-kitti train: the source domain (SemanticKITTI analogue)
stream sim-kitti-train
classes s2s
image 620x188
default style=kitti lidar=hdl64 camera=kitti-full conditions=varied-sun+summer frames=60 step=0.8
sequence train-00 seed=1000
sequence train-01 seed=1001
sequence train-02 seed=1002
sequence train-03 seed=1003
sequence train-04 seed=1004
sequence train-05 seed=1005
sequence train-06 seed=1006
sequence train-07 seed=1007
sequence train-08 seed=1008
sequence train-09 seed=1009
sequence train-10 seed=1010
sequence train-11 seed=1011
sequence train-12 seed=1012
sequence train-13 seed=1013
sequence train-14 seed=1014
sequence train-15 seed=1015
)";

const char* kSimKittiVal = R"(# sim-kitti val: held-out scenes of the source domain
stream sim-kitti-val
classes s2s
image 620x188
default style=kitti lidar=hdl64 camera=kitti-full conditions=varied-sun+summer frames=40 step=0.8
sequence val-00 seed=2000
sequence val-01 seed=2001
sequence val-02 seed=2002
sequence val-03 seed=2003
)";

// S-to-S analogue: 12 sequences in the paper's order (seasons -> illumination -> weather), each
// its own scene; Synthia's 64-line depth-image LiDAR over [-15, 15] deg and a wider camera that
// sits at the LiDAR. Place styles by Synthia sequence number: 01 and 05 big city, 02 old town,
// 04 small town.
const char* kS2S = R"(# s2s: SemanticKITTI-to-Synthia analogue, the paper's order
stream s2s
classes s2s
image 240x151
default lidar=synthia64 camera=wide frames=40 step=0.8
sequence 01-Spring  seed=1101 style=city    conditions=day+spring
sequence 02-Summer  seed=1202 style=oldtown conditions=day+summer
sequence 04-Fall    seed=1404 style=town    conditions=day+fall
sequence 05-Winter  seed=1505 style=city    conditions=overcast+winter
sequence 01-Dawn    seed=2101 style=city    conditions=dawn
sequence 02-Night   seed=2202 style=oldtown conditions=night
sequence 04-Sunset  seed=2404 style=town    conditions=sunset
sequence 05-W-night seed=2505 style=city    conditions=winter+night
sequence 01-Fog     seed=3101 style=city    conditions=fog
sequence 02-S-Rain  seed=3202 style=oldtown conditions=soft-rain
sequence 04-R-Night seed=3404 style=town    conditions=night+rain
sequence 05-Rain    seed=3505 style=city    conditions=rain
)";

// S-to-W analogue: Day at other places (O), Phoenix (P), San Francisco (S), Dawn/Dusk, Night;
// each cut in two halves of one drive, in the paper's order. Waymo TOP-like LiDAR and a 50 deg
// front camera.
const char* kS2W = R"(# s2w: SemanticKITTI-to-Waymo analogue, the paper's order
stream s2w
classes s2w
image 240x151
default lidar=waymo64 camera=waymo frames=30 step=0.9
sequence D-O-1 seed=4101 style=suburb  conditions=varied-sun part=1/2
sequence D-P-1 seed=4202 style=phoenix conditions=day        part=1/2
sequence D-S-1 seed=4303 style=sf      conditions=varied-sun part=1/2
sequence DD-1  seed=4404 style=suburb  conditions=sunset     part=1/2
sequence N-1   seed=4505 style=phoenix conditions=night      part=1/2
sequence D-O-2 seed=4101 style=suburb  conditions=varied-sun part=2/2
sequence D-P-2 seed=4202 style=phoenix conditions=day        part=2/2
sequence D-S-2 seed=4303 style=sf      conditions=varied-sun part=2/2
sequence DD-2  seed=4404 style=suburb  conditions=sunset     part=2/2
sequence N-2   seed=4505 style=phoenix conditions=night      part=2/2
)";

const std::map<std::string, std::string>& texts() {
  static const std::map<std::string, std::string> m = {
      {"sim-kitti-train", kSimKittiTrain}, {"sim-kitti-val", kSimKittiVal}, {"s2s", kS2S}, {"s2w", kS2W}};
  return m;
}

}  // namespace

std::vector<std::string> builtin_stream_names() { return {"sim-kitti-train", "sim-kitti-val", "s2s", "s2w"}; }

const std::string& builtin_stream_text(const std::string& name) {
  auto it = texts().find(name);
  COMAC_CHECK(it != texts().end(), "unknown built-in stream '", name,
              "' (known: sim-kitti-train, sim-kitti-val, s2s, s2w)");
  return it->second;
}

StreamConfig builtin_stream(const std::string& bench, const std::string& split) {
  std::string name = bench;
  if (bench == "sim-kitti") {
    COMAC_CHECK(split == "train" || split == "val", "benchmark sim-kitti: split '", split, "' (known: train, val)");
    name = "sim-kitti-" + split;
  } else {
    COMAC_CHECK(bench == "s2s" || bench == "s2w" || bench.rfind("sim-kitti-", 0) == 0, "unknown benchmark '", bench,
                "' (known: sim-kitti, s2s, s2w)");
  }
  return parse_stream_config(builtin_stream_text(name), "builtin:" + name);
}

}  // namespace comac::data
