#include "comac/data/sim/camera.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "comac/data/sim/hash_noise.h"
#include "tensor/threads.h"

namespace comac::data::sim {

namespace {

// Display curve: linear radiance (after exposure) -> [0, 1], a soft shoulder then sRGB gamma.
// Tabulated: three pow() per pixel would cost more than the ray casting.
struct ToneCurve {
  static constexpr int kSize = 4096;
  static constexpr float kMax = 8.0f;  // exposure-scaled radiance covered by the table
  std::array<float, kSize + 1> table;
  ToneCurve() {
    for (int i = 0; i <= kSize; ++i) {
      float x = kMax * i / kSize;
      float y = 1.0f - std::exp(-1.1f * x);
      table[i] = y <= 0.0031308f ? 12.92f * y : 1.055f * std::pow(y, 1.0f / 2.4f) - 0.055f;
    }
  }
  float operator()(float x) const {
    if (!(x > 0)) return 0;
    float f = x * (kSize / kMax);
    if (f >= kSize) return table[kSize];
    int i = static_cast<int>(f);
    float t = f - i;
    return table[i] + (table[i + 1] - table[i]) * t;
  }
};
const ToneCurve& tone() {
  static const ToneCurve t;
  return t;
}

// Sensor noise (signal-dependent, times the gain) on one pixel, then 8-bit quantisation (as a PNG
// reads back). Every draw is a hash of (frame, pixel).
inline void finish_pixel(float* image, int64_t HW, int64_t i, const float rgb[3], float sigma, uint64_t frame_seed) {
  const uint64_t h = hash3(frame_seed, i, kSaltPixel);
  const uint64_t h2 = mix64(h);
  const float luma_noise = approx_normal(h);
  for (int ch = 0; ch < 3; ++ch) {
    // Chroma: a triangular variate from two 10-bit uniforms of the second hash.
    const float u1 = static_cast<float>((h2 >> (20 * ch)) & 1023) * (1.0f / 1024.0f);
    const float u2 = static_cast<float>((h2 >> (20 * ch + 10)) & 1023) * (1.0f / 1024.0f);
    const float chroma = (u1 + u2 - 1.0f) * 2.45f;  // unit variance
    float v = rgb[ch];
    v += sigma * (0.6f + 0.8f * std::sqrt(std::max(v, 0.0f))) * (0.7f * luma_noise + 0.5f * chroma);
    image[ch * HW + i] = static_cast<float>(static_cast<int>(clamp01(v) * 255.0f + 0.5f)) / 255.0f;
  }
}

}  // namespace

void render_camera(float* image, int32_t* raw_labels, float* depth, std::vector<float>& scratch,
                   const Scene& scene, const Lighting& L, const CameraConfig& cam, const EgoPose& pose,
                   const Condition& cond, uint64_t frame_seed) {
  const int64_t H = cam.height, W = cam.width, HW = H * W;
  scratch.resize(static_cast<size_t>(3 * HW));
  float* disp = scratch.data();  // display values before rain and noise
  const float cy = std::cos(pose.yaw), sy = std::sin(pose.yaw);
  const Vec3 origin = pose.sensor + rotate_z(cam.offset, cy, sy);
  const ToneCurve& curve = tone();
  const float inv_fx = static_cast<float>(1.0 / cam.fx), inv_fy = static_cast<float>(1.0 / cam.fy);
  const float ccx = static_cast<float>(cam.cx), ccy = static_cast<float>(cam.cy);
  const float exposure = L.exposure;
  const float diag2 = static_cast<float>(W * W + H * H) * 0.25f;
  const float rain = cond.weather.rain;
  const float sigma = cond.camera_noise * cond.light.gain;
  // Without rain the noise is applied in the tile pass itself; rain's blur needs the neighbours,
  // so then the tiles go to `disp` and one more pass blurs, adds noise and quantises. (Few
  // parallel regions: on a busy machine each one can wait a scheduler slice for a thread.)

  // 4 x 4 pixel tiles: 16 coherent primary rays in one Embree packet, then one packet of
  // shadow rays towards the sun for the tile's lit surfaces (7x faster than single rays).
  const int64_t tiles_y = (H + 3) / 4, tiles_x = (W + 3) / 4;
#pragma omp parallel for num_threads(comac::num_threads()) schedule(dynamic, 1)
  for (int64_t ty = 0; ty < tiles_y; ++ty) {
    RayPacket16 rays = new_ray_packet(), shadows = new_ray_packet();
    Hit hits[16];
    bool got[16], blocked[16];
    Vec3 view[16], pos[16];
    float dnorm[16];
    for (int64_t tx = 0; tx < tiles_x; ++tx) {
      for (int k = 0; k < 16; ++k) {
        const int64_t r = 4 * ty + k / 4, c = 4 * tx + k % 4;
        rays.valid[k] = r < H && c < W;
        // Camera ray (x right, y down, z forward; z = 1 so that t is the z-depth), to the LiDAR
        // frame (x forward, y left, z up), to the world.
        const float xc = (static_cast<float>(c) + 0.5f - ccx) * inv_fx;
        const float yc = (static_cast<float>(r) + 0.5f - ccy) * inv_fy;
        const Vec3 dw = rotate_z(Vec3(1.0f, -xc, -yc), cy, sy);
        dnorm[k] = length(dw);
        view[k] = dw * (1.0f / dnorm[k]);
        rays.ox[k] = origin.x, rays.oy[k] = origin.y, rays.oz[k] = origin.z;
        rays.dx[k] = dw.x, rays.dy[k] = dw.y, rays.dz[k] = dw.z;
        rays.tnear[k] = 0.05f;
        rays.tfar[k] = 2000.0f;
      }
      scene.intersect16(rays, hits, got);
      bool any_shadow = false;
      for (int k = 0; k < 16; ++k) {
        shadows.valid[k] = false;
        if (!got[k]) continue;
        pos[k] = origin + Vec3(rays.dx[k], rays.dy[k], rays.dz[k]) * hits[k].t;
        if (!needs_sun_ray(L, hits[k].normal)) continue;
        const Vec3 o = shadow_origin(pos[k], hits[k].normal);
        shadows.valid[k] = any_shadow = true;
        shadows.ox[k] = o.x, shadows.oy[k] = o.y, shadows.oz[k] = o.z;
        shadows.dx[k] = L.sun_dir.x, shadows.dy[k] = L.sun_dir.y, shadows.dz[k] = L.sun_dir.z;
        shadows.tnear[k] = 0.0f;
        shadows.tfar[k] = 400.0f;
      }
      if (any_shadow) scene.occluded16(shadows, blocked);
      for (int k = 0; k < 16; ++k) {
        if (!rays.valid[k]) continue;
        const int64_t r = 4 * ty + k / 4, c = 4 * tx + k % 4, i = r * W + c;
        Vec3 rad;
        if (got[k]) {
          const bool sun = shadows.valid[k] && !blocked[k];
          rad = shade_hit(scene, L, hits[k], pos[k], view[k], hits[k].t * dnorm[k], sun);
          raw_labels[i] = static_cast<int32_t>(fine_class_raw_id(scene.part(hits[k].part).fine));
          depth[i] = hits[k].t;
        } else {
          rad = sky_radiance(L, view[k]);
          if (L.fog_density > 0) {
            float T = std::exp(-L.fog_density * 600.0f);
            rad = rad * T + L.fog_colour * (1 - T);
          }
          raw_labels[i] = 0;
          depth[i] = 0;
        }
        const float dx = static_cast<float>(c) - 0.5f * W, dy = static_cast<float>(r) - 0.5f * H;
        const float e = exposure * (1.0f - 0.22f * (dx * dx + dy * dy) / diag2);  // with vignetting
        const float rgb[3] = {curve(rad.x * e), curve(rad.y * e), curve(rad.z * e)};
        if (rain > 0) {
          disp[i] = rgb[0], disp[HW + i] = rgb[1], disp[2 * HW + i] = rgb[2];
        } else {
          finish_pixel(image, HW, i, rgb, sigma, frame_seed);
        }
      }
    }
  }

  if (rain <= 0) return;
  // Streaks: short bright slanted lines; a fixed count for the frame, each one a hash.
  const int64_t streaks = static_cast<int64_t>(rain * 700.0f * static_cast<float>(HW) / (480.0f * 302.0f));
  const float bright = L.car_lights > 0 ? 0.55f : 0.85f;
  const float slant = 0.18f;
  for (int64_t s = 0; s < streaks; ++s) {
    uint64_t h = hash3(frame_seed, s, kSaltStreaks);
    float x0 = u01(h) * W, y0 = u01(h, 16) * H;
    int len = static_cast<int>((6.0f + 14.0f * u01(mix64(h))) * H / 302.0f) + 2;
    float alpha = (0.10f + 0.18f * u01(mix64(h), 8)) * (0.5f + 0.5f * rain);
    for (int k = 0; k < len; ++k) {
      int64_t rr = static_cast<int64_t>(y0) + k, cc = static_cast<int64_t>(x0 + slant * k);
      if (rr < 0 || rr >= H || cc < 0 || cc >= W) break;
      for (int ch = 0; ch < 3; ++ch) {
        float& v = disp[ch * HW + rr * W + cc];
        v += (bright - v) * alpha;
      }
    }
  }
  // Blur: drops on the lens and spray soften the image (3 x 3 box, blended by rain), then noise.
  const float a = 0.75f * rain;
#pragma omp parallel for num_threads(comac::num_threads())
  for (int64_t r = 0; r < H; ++r) {
    for (int64_t c = 0; c < W; ++c) {
      float rgb[3];
      for (int ch = 0; ch < 3; ++ch) {
        const float* src = disp + ch * HW;
        float sum = 0;
        int n = 0;
        for (int64_t rr = std::max<int64_t>(0, r - 1); rr <= std::min(H - 1, r + 1); ++rr)
          for (int64_t cc = std::max<int64_t>(0, c - 1); cc <= std::min(W - 1, c + 1); ++cc, ++n) sum += src[rr * W + cc];
        rgb[ch] = src[r * W + c] * (1 - a) + (sum / n) * a;
      }
      finish_pixel(image, HW, r * W + c, rgb, sigma, frame_seed);
    }
  }
}

}  // namespace comac::data::sim
