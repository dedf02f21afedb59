#include "comac/data/sim/lidar.h"

#include <cmath>

#include "comac/data/geometry/projection.h"
#include "comac/data/sim/hash_noise.h"
#include "comac/data/sim/shading.h"
#include "tensor/threads.h"

namespace comac::data::sim {

namespace {
// Azimuth window: the camera's half field of view plus a margin (the camera sits ahead of the
// LiDAR, so in-view points are never at wider angles than the camera's own).
struct Window {
  float az0, az1;
  int64_t columns;
};
Window window(const LidarConfig& l, const CameraConfig& c) {
  float half = camera_half_hfov(c) + deg2rad(1.0f);
  Window w;
  w.az0 = -half;
  w.az1 = half;
  w.columns = static_cast<int64_t>(std::ceil((w.az1 - w.az0) / deg2rad(l.azimuth_step_deg)));
  return w;
}
}  // namespace

int64_t lidar_rays(const LidarConfig& lidar, const CameraConfig& camera) {
  return window(lidar, camera).columns * static_cast<int64_t>(lidar.elevations_deg.size());
}

void cast_lidar(std::vector<LidarPoint>& out, std::vector<LidarPoint>& slots, std::vector<uint8_t>& valid,
                const Scene& scene, const LidarConfig& lidar, const CameraConfig& camera,
                const Mat34& P, const Condition& cond, const EgoPose& pose, uint64_t frame_seed) {
  const Window win = window(lidar, camera);
  const int64_t beams = static_cast<int64_t>(lidar.elevations_deg.size());
  const int64_t rays = beams * win.columns;
  slots.resize(static_cast<size_t>(rays));
  valid.assign(static_cast<size_t>(rays), 0);
  const float cy = std::cos(pose.yaw), sy = std::sin(pose.yaw);
  const Weather& w = cond.weather;
  const float range_sigma = cond.lidar_range_noise * (1.0f + 1.5f * w.rain);
  // Rain: a share of returns lost outright, more with range; a few rays stopped by drops.
  const float rain_drop = 0.25f * w.rain, rain_ext = 0.006f * w.rain, drop_hit = 0.035f * w.rain;
  const int64_t H = camera.height, W = camera.width;

  // Rays in packets of 16 consecutive azimuths of one beam (coherent: Embree's packet kernels).
  const int64_t chunks = (win.columns + 15) / 16;
#pragma omp parallel for num_threads(comac::num_threads()) schedule(dynamic, 1)
  for (int64_t b = 0; b < beams; ++b) {
    const float el = deg2rad(lidar.elevations_deg[b]);
    const float ce = std::cos(el), se = std::sin(el);
    RayPacket16 packet = new_ray_packet();
    Hit hits[16];
    bool got16[16];
    Vec3 dls[16], dws[16];
    for (int64_t chunk = 0; chunk < chunks; ++chunk) {
      for (int j = 0; j < 16; ++j) {
        const int64_t k = 16 * chunk + j;
        packet.valid[j] = k < win.columns;
        const int64_t ray = b * win.columns + k;
        float az;
        if (lidar.random_azimuth)
          az = win.az0 + (win.az1 - win.az0) * u01(hash3(frame_seed, ray, kSaltAzimuth));
        else
          az = win.az0 + (static_cast<float>(k) + 0.5f) * (win.az1 - win.az0) / static_cast<float>(win.columns);
        dls[j] = Vec3(ce * std::cos(az), ce * std::sin(az), se);  // LiDAR frame
        dws[j] = rotate_z(dls[j], cy, sy);
        packet.ox[j] = pose.sensor.x, packet.oy[j] = pose.sensor.y, packet.oz[j] = pose.sensor.z;
        packet.dx[j] = dws[j].x, packet.dy[j] = dws[j].y, packet.dz[j] = dws[j].z;
        packet.tnear[j] = lidar.min_range;
        packet.tfar[j] = lidar.max_range;
      }
      scene.intersect16(packet, hits, got16);
      for (int j = 0; j < 16; ++j) {
        if (!packet.valid[j]) continue;
        const int64_t ray = b * win.columns + 16 * chunk + j;
        const Vec3& dl = dls[j];
        const Vec3& dw = dws[j];
        const Hit& hit = hits[j];
        bool got = got16[j];
        float range = got ? hit.t : 0;
        int32_t raw = 0;
        uint32_t part = UINT32_MAX;
        float intensity = 0;
        const uint64_t h_drop = hash3(frame_seed, ray, kSaltDrop);
        if (got) {
          float keep = (1.0f - cond.lidar_dropout) * std::exp(-2.0f * w.lidar_fog_density * range) *
                       (1.0f - rain_drop) * std::exp(-2.0f * rain_ext * range);
          if (u01(h_drop) >= keep) got = false;
        }
        if (got) {
          const Part& pt = scene.part(hit.part);
          const Vec3 p = pose.sensor + dw * range;
          float refl = lidar_reflectivity(pt, p, hit.normal, cond);
          float cosi = std::fabs(dot(hit.normal, dw));
          intensity = refl * (0.25f + 0.75f * cosi) * std::exp(-range / 250.0f);
          raw = static_cast<int32_t>(fine_class_raw_id(pt.fine));
          part = hit.part;
        }
        // Fog backscatter: a lost (or absent) return may report a point in the fog itself.
        const uint64_t h_early = hash3(frame_seed, ray, kSaltEarly);
        if (w.fog_early_return > 0 && !got && u01(h_early) < w.fog_early_return) {
          float r = lidar.min_range + 0.5f - std::log(1.0f - u01(h_early, 8) * 0.999f) * 5.0f;
          if (r < lidar.max_range && (range == 0 || r < range)) {
            got = true, range = r, raw = 1, part = UINT32_MAX;
            intensity = 0.02f + 0.06f * u01(h_early, 32);
          }
        }
        // Raindrops close to the sensor.
        const uint64_t h_rain = hash3(frame_seed, ray, kSaltRainPoint);
        if (drop_hit > 0 && u01(h_rain) < drop_hit) {
          float r = lidar.min_range + 0.3f + 10.0f * u01(h_rain, 8);
          if (!got || r < range) {
            got = true, range = r, raw = 1, part = UINT32_MAX;
            intensity = 0.01f + 0.05f * u01(h_rain, 32);
          }
        }
        if (!got) continue;
        range += range_sigma * approx_normal(hash3(frame_seed, ray, kSaltRange));
        intensity += cond.lidar_intensity_noise * approx_normal(hash3(frame_seed, ray, kSaltIntensity));
        intensity = clamp01(intensity);
        LidarPoint q;
        q.x = dl.x * range, q.y = dl.y * range, q.z = dl.z * range;
        q.intensity = intensity;
        q.raw = raw;
        q.part = part;
        if (!project_point(&q.row, &q.col, q.x, q.y, q.z, P, H, W)) continue;
        slots[ray] = q;
        valid[ray] = 1;
      }
    }
  }
  out.clear();
  for (int64_t r = 0; r < rays; ++r)
    if (valid[r]) out.push_back(slots[r]);
}

}  // namespace comac::data::sim
