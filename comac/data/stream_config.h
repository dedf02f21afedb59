// Stream configuration: an ordered list of sequences, as text (config, not code).
//
//   # comment
//   stream s2s                  the stream's name
//   classes s2s                 class set: s2s or s2w
//   image 240x151               camera image size (width x height)
//   default key=value ...       defaults for the sequence lines that follow
//   sequence NAME key=value ... one sequence
//
// Sequence keys: seed (scene seed), frames, part=k/n (this sequence is part k of one trajectory
// cut into n: the parts share the scene and drive on), conditions (presets joined by '+', see
// sim/conditions.h), style (sim/style.h), lidar and camera (sim/sensors.h), step (metres per
// frame), path (a SemanticKITTI sequence folder to read instead of simulating), and overrides of
// the LiDAR preset: lidar_beams, lidar_top, lidar_bottom (degrees; beams evenly between them),
// lidar_step (azimuth degrees), lidar_height (m), lidar_range (max range, m).
#pragma once
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace comac::data {

struct SequenceSpec {
  std::string name;
  uint64_t seed = 1;
  int64_t frames = 40;
  int part = 1, parts = 1;
  std::string conditions = "day";
  std::string style = "kitti";
  std::string lidar = "hdl64";
  std::string camera = "kitti";
  float step = 0.8f;  // 8 m/s at 10 Hz
  std::string path;   // non-empty: SemanticKITTI folder
  // LiDAR overrides (0 or NaN: the preset's value).
  int lidar_beams = 0;
  float lidar_top = NAN, lidar_bottom = NAN, lidar_step = 0, lidar_height = 0, lidar_range = 0;
  int line = 0;       // where it was declared, for errors
};

struct StreamConfig {
  std::string name;
  std::string classes = "s2s";
  int64_t width = 240, height = 151;
  std::vector<SequenceSpec> sequences;
  std::string origin;  // file name or "builtin:<name>"
};

// Parses the format above; errors name `origin` and the line.
StreamConfig parse_stream_config(const std::string& text, const std::string& origin);
StreamConfig load_stream_config(const std::string& path);
// The text of a built-in stream: "sim-kitti-train", "sim-kitti-val", "s2s", "s2w".
const std::string& builtin_stream_text(const std::string& name);
std::vector<std::string> builtin_stream_names();
// `bench` = sim-kitti (split train or val), s2s or s2w.
StreamConfig builtin_stream(const std::string& bench, const std::string& split = "train");
// Writes a config back as text (parse_stream_config(to_text(c)) == c).
std::string to_text(const StreamConfig& config);

}  // namespace comac::data
