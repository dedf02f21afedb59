#include <gtest/gtest.h>

#include "comac/data/sim/conditions.h"
#include "comac/data/stream.h"
#include "comac/data/stream_config.h"
#include "tests/support/error_text.h"

using namespace comac;
using namespace comac::data;

namespace {
std::vector<std::string> names(const StreamConfig& c) {
  std::vector<std::string> v;
  for (auto& s : c.sequences) v.push_back(s.name);
  return v;
}
}  // namespace

TEST(StreamConfig, S2SIsThePapersTwelveSequencesInOrder) {
  StreamConfig c = builtin_stream("s2s");
  EXPECT_EQ(names(c), (std::vector<std::string>{"01-Spring", "02-Summer", "04-Fall", "05-Winter", "01-Dawn",
                                                 "02-Night", "04-Sunset", "05-W-night", "01-Fog", "02-S-Rain",
                                                 "04-R-Night", "05-Rain"}));
  EXPECT_EQ(c.classes, "s2s");
  std::set<uint64_t> seeds;
  for (auto& s : c.sequences) {
    seeds.insert(s.seed);
    EXPECT_EQ(s.lidar, "synthia64");
  }
  EXPECT_EQ(seeds.size(), 12u);  // each its own scene
}

TEST(StreamConfig, S2WIsTenHalvesInOrder) {
  StreamConfig c = builtin_stream("s2w");
  EXPECT_EQ(names(c), (std::vector<std::string>{"D-O-1", "D-P-1", "D-S-1", "DD-1", "N-1", "D-O-2", "D-P-2", "D-S-2",
                                                 "DD-2", "N-2"}));
  EXPECT_EQ(c.classes, "s2w");
  for (int i = 0; i < 5; ++i) {  // the two halves share the scene and continue the drive
    EXPECT_EQ(c.sequences[i].seed, c.sequences[i + 5].seed);
    EXPECT_EQ(c.sequences[i].part, 1);
    EXPECT_EQ(c.sequences[i + 5].part, 2);
    EXPECT_EQ(c.sequences[i].conditions, c.sequences[i + 5].conditions);
  }
}

TEST(StreamConfig, SimKittiHasDisjointTrainAndValidationScenes) {
  StreamConfig tr = builtin_stream("sim-kitti", "train"), va = builtin_stream("sim-kitti", "val");
  for (auto& a : tr.sequences)
    for (auto& b : va.sequences) EXPECT_NE(a.seed, b.seed);
  EXPECT_EQ(tr.sequences[0].lidar, "hdl64");
  EXPECT_THROW(builtin_stream("sim-kitti", "test"), Error);
  EXPECT_THROW(builtin_stream("kitti"), Error);
}

TEST(StreamConfig, TextRoundTrip) {
  for (auto& n : builtin_stream_names()) {
    StreamConfig a = parse_stream_config(builtin_stream_text(n), n);
    StreamConfig b = parse_stream_config(to_text(a), n);
    ASSERT_EQ(a.sequences.size(), b.sequences.size());
    for (size_t i = 0; i < a.sequences.size(); ++i) {
      EXPECT_EQ(a.sequences[i].name, b.sequences[i].name);
      EXPECT_EQ(a.sequences[i].seed, b.sequences[i].seed);
      EXPECT_EQ(a.sequences[i].conditions, b.sequences[i].conditions);
      EXPECT_EQ(a.sequences[i].part, b.sequences[i].part);
      EXPECT_EQ(a.sequences[i].step, b.sequences[i].step);
    }
    EXPECT_EQ(a.width, b.width);
  }
}

TEST(StreamConfig, ErrorsNameTheLine) {
  std::string e = test::error_text([] { parse_stream_config("stream x\nsequence a seed=1\nsequence b sede=2\n", "cfg.txt"); });
  EXPECT_NE(e.find("cfg.txt:3"), std::string::npos) << e;
  EXPECT_NE(e.find("sede"), std::string::npos) << e;
  e = test::error_text([] { parse_stream_config("sequence a frames=0\n", "c"); });
  EXPECT_NE(e.find("c:1"), std::string::npos) << e;
  e = test::error_text([] { parse_stream_config("sequence a\nsequence a\n", "c"); });
  EXPECT_NE(e.find("twice"), std::string::npos) << e;
  e = test::error_text([] { parse_stream_config("# nothing\n", "empty.cfg"); });
  EXPECT_NE(e.find("no sequence"), std::string::npos) << e;
  e = test::error_text([] { parse_stream_config("image 480by302\nsequence a\n", "c"); });
  EXPECT_NE(e.find("c:1"), std::string::npos) << e;
}

TEST(StreamConfig, OptionsReverseSelectAndOverride) {
  StreamOptions o;
  o.reverse = true;
  o.frames = 3;
  Stream s(builtin_stream("s2s"), o);
  EXPECT_EQ(s.sequences().front().name, "05-Rain");
  EXPECT_EQ(s.sequences().back().name, "01-Spring");
  EXPECT_EQ(s.total_frames(), 36);
  StreamOptions one;
  one.sequence = "02-Night";
  EXPECT_EQ(Stream(builtin_stream("s2s"), one).sequences().size(), 1u);
  one.sequence = "02-Nite";
  EXPECT_THROW(Stream(builtin_stream("s2s"), one), Error);
}

TEST(Conditions, ComposeAcrossGroupsInAnyOrder) {
  using namespace comac::data::sim;
  Condition a = make_condition("winter+night"), b = make_condition("night+winter");
  EXPECT_EQ(a.light.sun_intensity, 0.0f);
  EXPECT_GT(a.season.snow, 0.0f);
  EXPECT_EQ(a.light.exposure, b.light.exposure);
  EXPECT_EQ(a.season.snow, b.season.snow);
  Condition r = make_condition("night+rain");
  EXPECT_GT(r.weather.rain, 0.0f);
  EXPECT_GT(r.light.headlights, 0.0f);
  Condition d = make_condition("");
  EXPECT_EQ(d.weather.rain, 0.0f);
  EXPECT_GT(d.light.sun_intensity, 0.0f);
  std::string e = test::error_text([] { make_condition("night+snowstorm"); });
  EXPECT_NE(e.find("snowstorm"), std::string::npos) << e;
}

TEST(StreamConfig, LidarOverrides) {
  StreamConfig c = parse_stream_config(
      "sequence a lidar=hdl64 lidar_beams=16 lidar_top=5 lidar_bottom=-20 lidar_step=0.5 lidar_height=2.5 "
      "lidar_range=60\nsequence b lidar=hdl32\n",
      "c");
  const SequenceSpec& a = c.sequences[0];
  EXPECT_EQ(a.lidar_beams, 16);
  EXPECT_EQ(a.lidar_top, 5.0f);
  EXPECT_EQ(a.lidar_height, 2.5f);
  EXPECT_TRUE(std::isnan(c.sequences[1].lidar_top));
  StreamConfig back = parse_stream_config(to_text(c), "c");
  EXPECT_EQ(back.sequences[0].lidar_range, 60.0f);
  EXPECT_EQ(back.sequences[0].lidar_bottom, -20.0f);
  std::string e = test::error_text([] { parse_stream_config("sequence a lidar_beams=1\n", "c"); });
  EXPECT_NE(e.find("lidar_beams"), std::string::npos) << e;
}
