#include "comac/data/sim/sensors.h"

#include <algorithm>
#include <cmath>

#include "tensor/error.h"

namespace comac::data::sim {

void set_even_beams(LidarConfig& l, int n, float top, float bottom) {
  COMAC_CHECK(n >= 2 && top > bottom, "LiDAR ", l.name, ": ", n, " beams from ", top, " to ", bottom,
              " deg (need >= 2 beams, top above bottom)");
  l.elevations_deg.clear();
  for (int i = 0; i < n; ++i) l.elevations_deg.push_back(top + (bottom - top) * i / (n - 1));
}

LidarConfig lidar_preset(const std::string& name) {
  LidarConfig l;
  l.name = name;
  auto even = [&](int n, float top, float bottom) { set_even_beams(l, n, top, bottom); };
  if (name == "hdl64") {
    for (int i = 0; i < 32; ++i) l.elevations_deg.push_back(2.0f + (-8.33f - 2.0f) * i / 31);
    for (int i = 0; i < 32; ++i) l.elevations_deg.push_back(-8.83f + (-24.9f + 8.83f) * i / 31);
    return l;
  }
  if (name == "synthia64") {
    even(64, 15.0f, -15.0f);
    l.azimuth_step_deg = 0.32f;
    l.random_azimuth = true;
    l.height = 1.6f;
    return l;
  }
  if (name == "waymo64") {
    even(64, 2.4f, -17.6f);
    l.azimuth_step_deg = 0.16f;
    l.height = 2.1f;
    return l;
  }
  if (name == "hdl32") {
    even(32, 10.67f, -30.67f);
    l.azimuth_step_deg = 0.2f;
    l.height = 1.8f;
    return l;
  }
  std::string known;
  for (auto& n : lidar_preset_names()) known += (known.empty() ? "" : ", ") + n;
  throw Error(str("unknown LiDAR preset '", name, "' (known: ", known, ")"));
}

std::vector<std::string> lidar_preset_names() { return {"hdl64", "synthia64", "waymo64", "hdl32"}; }
std::vector<std::string> camera_preset_names() { return {"kitti", "kitti-full", "wide", "waymo"}; }

CameraConfig camera_preset(const std::string& name, int64_t width, int64_t height) {
  COMAC_CHECK(width >= 16 && height >= 16 && width <= 8192 && height <= 8192, "camera: size ", width, " x ",
              height, " outside 16..8192");
  CameraConfig c;
  c.name = name;
  c.width = width;
  c.height = height;
  const double W = static_cast<double>(width), H = static_cast<double>(height);
  if (name == "kitti") {
    c.fx = c.fy = 721.5377 * W / 480.0;
    c.cx = W / 2;
    c.cy = H * (172.854 - 74.0) / 302.0;  // KITTI's cy in the bottom 302 rows of 376
    return c;
  }
  if (name == "kitti-full") {
    c.fx = c.fy = 721.5377 * W / 1241.0;
    c.cx = 0.49 * W;
    c.cy = 0.46 * H;
    return c;
  }
  if (name == "wide" || name == "waymo") {
    c.fx = c.fy = (W / 2) / std::tan(25.0 * 3.14159265358979 / 180.0);
    c.cx = W / 2;
    c.cy = name == "wide" ? H / 2 : 0.45 * H;
    c.offset = name == "wide" ? Vec3(0, 0, 0) : Vec3(0.1f, 0, -0.25f);
    return c;
  }
  std::string known;
  for (auto& n : camera_preset_names()) known += (known.empty() ? "" : ", ") + n;
  throw Error(str("unknown camera preset '", name, "' (known: ", known, ")"));
}

Calib rig_calib(const CameraConfig& cam) {
  Calib c;
  c.P2 = {cam.fx, 0, cam.cx, 0, 0, cam.fy, cam.cy, 0, 0, 0, 1, 0};
  // Rows: camera x = -LiDAR y, camera y = -LiDAR z, camera z = LiDAR x; t = -R * offset.
  const double ox = cam.offset.x, oy = cam.offset.y, oz = cam.offset.z;
  c.velo_to_cam = {0, -1, 0, oy, 0, 0, -1, oz, 1, 0, 0, -ox, 0, 0, 0, 1};
  return c;
}

float camera_half_hfov(const CameraConfig& cam) {
  double half = std::max(cam.cx, static_cast<double>(cam.width) - cam.cx);
  return static_cast<float>(std::atan(half / cam.fx));
}

}  // namespace comac::data::sim
