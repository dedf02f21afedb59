#include "comac/data/sim/shapes.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

#include "comac/data/sim/hash_noise.h"

namespace comac::data::sim {

// Large quads (ground, road, lawns) are cut into tiles of at most kTile metres: one huge
// triangle overlaps every BVH node and slows every ray down.
constexpr float kTile = 8.0f;

void add_quad(Scene& s, const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, uint32_t part) {
  const int nu = std::max(1, static_cast<int>(std::ceil(std::max(length(b - a), length(c - d)) / kTile)));
  const int nv = std::max(1, static_cast<int>(std::ceil(std::max(length(d - a), length(c - b)) / kTile)));
  auto at = [&](int i, int j) {  // bilinear point i/nu along a->b, j/nv along a->d
    float u = static_cast<float>(i) / nu, v = static_cast<float>(j) / nv;
    return lerp(lerp(a, b, u), lerp(d, c, u), v);
  };
  std::vector<uint32_t> id((nu + 1) * (nv + 1));
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i <= nu; ++i) id[j * (nu + 1) + i] = s.add_vertex(at(i, j));
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      uint32_t i0 = id[j * (nu + 1) + i], i1 = id[j * (nu + 1) + i + 1];
      uint32_t i2 = id[(j + 1) * (nu + 1) + i + 1], i3 = id[(j + 1) * (nu + 1) + i];
      s.add_triangle(i0, i1, i2, part);
      s.add_triangle(i0, i2, i3, part);
    }
}

namespace {
// The 8 corners of a (tapered) box: bottom 0-3, top 4-7, counter-clockwise seen from above.
void box_faces(Scene& s, const std::array<Vec3, 8>& v, uint32_t part, uint32_t top) {
  uint32_t id[8];
  for (int i = 0; i < 8; ++i) id[i] = s.add_vertex(v[i]);
  auto quad = [&](int a, int b, int c, int d, uint32_t p) {
    s.add_triangle(id[a], id[b], id[c], p);
    s.add_triangle(id[a], id[c], id[d], p);
  };
  quad(0, 1, 5, 4, part);
  quad(1, 2, 6, 5, part);
  quad(2, 3, 7, 6, part);
  quad(3, 0, 4, 7, part);
  quad(4, 5, 6, 7, top);
  quad(3, 2, 1, 0, part);
}
}  // namespace

namespace {
void tapered_box(Scene& s, float cx, float cy, float z0, float lx, float ly, float lz, float tx, float ty,
                 float shift, float yaw, uint32_t part, uint32_t top) {
  const float c = std::cos(yaw), sn = std::sin(yaw);
  auto at = [&](float x, float y, float z) { return Vec3(cx + c * x - sn * y, cy + sn * x + c * y, z); };
  std::array<Vec3, 8> v = {
      at(-lx / 2, -ly / 2, z0), at(lx / 2, -ly / 2, z0), at(lx / 2, ly / 2, z0), at(-lx / 2, ly / 2, z0),
      at(shift - tx / 2, -ty / 2, z0 + lz), at(shift + tx / 2, -ty / 2, z0 + lz),
      at(shift + tx / 2, ty / 2, z0 + lz), at(shift - tx / 2, ty / 2, z0 + lz),
  };
  box_faces(s, v, part, top);
}
}  // namespace

void add_box(Scene& s, float cx, float cy, float z0, float lx, float ly, float lz, float yaw, uint32_t part,
             uint32_t top) {
  tapered_box(s, cx, cy, z0, lx, ly, lz, lx, ly, 0, yaw, part, top);
}

void add_tapered_box(Scene& s, float cx, float cy, float z0, float lx, float ly, float lz, float tx, float ty,
                     float shift, float yaw, uint32_t part) {
  tapered_box(s, cx, cy, z0, lx, ly, lz, tx, ty, shift, yaw, part, part);
}

void add_cylinder(Scene& s, const Vec3& a, const Vec3& b, float radius, int sides, uint32_t part) {
  Vec3 axis = normalize(b - a);
  Vec3 helper = std::fabs(axis.z) < 0.9f ? Vec3(0, 0, 1) : Vec3(1, 0, 0);
  Vec3 u = normalize(cross(axis, helper)), w = cross(axis, u);
  std::vector<uint32_t> lo(sides), hi(sides);
  for (int i = 0; i < sides; ++i) {
    float t = 2 * kPi * i / sides;
    Vec3 off = (u * std::cos(t) + w * std::sin(t)) * radius;
    lo[i] = s.add_vertex(a + off);
    hi[i] = s.add_vertex(b + off);
  }
  uint32_t ca = s.add_vertex(a), cb = s.add_vertex(b);
  for (int i = 0; i < sides; ++i) {
    int j = (i + 1) % sides;
    s.add_triangle(lo[i], lo[j], hi[j], part);
    s.add_triangle(lo[i], hi[j], hi[i], part);
    s.add_triangle(ca, lo[j], lo[i], part);
    s.add_triangle(cb, hi[i], hi[j], part);
  }
}

void add_cone(Scene& s, const Vec3& base, float radius, float height, int sides, uint32_t part) {
  std::vector<uint32_t> ring(sides);
  for (int i = 0; i < sides; ++i) {
    float t = 2 * kPi * i / sides;
    ring[i] = s.add_vertex(base + Vec3(std::cos(t) * radius, std::sin(t) * radius, 0));
  }
  uint32_t apex = s.add_vertex(base + Vec3(0, 0, height)), centre = s.add_vertex(base);
  for (int i = 0; i < sides; ++i) {
    int j = (i + 1) % sides;
    s.add_triangle(ring[i], ring[j], apex, part);
    s.add_triangle(centre, ring[j], ring[i], part);
  }
}

namespace {
struct Icosphere {
  std::vector<Vec3> v;
  std::vector<std::array<uint32_t, 3>> f;
};
const Icosphere& icosphere1() {
  static const Icosphere ico = [] {
    Icosphere m;
    const float t = (1.0f + std::sqrt(5.0f)) / 2.0f;
    for (Vec3 p : {Vec3(-1, t, 0), Vec3(1, t, 0), Vec3(-1, -t, 0), Vec3(1, -t, 0), Vec3(0, -1, t), Vec3(0, 1, t),
                   Vec3(0, -1, -t), Vec3(0, 1, -t), Vec3(t, 0, -1), Vec3(t, 0, 1), Vec3(-t, 0, -1), Vec3(-t, 0, 1)})
      m.v.push_back(normalize(p));
    std::vector<std::array<uint32_t, 3>> f0 = {
        {0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
        {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
        {3, 8, 9},  {4, 9, 5},  {2, 4, 11},  {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
    auto midpoint = [&](uint32_t a, uint32_t b) {
      auto key = std::make_pair(std::min(a, b), std::max(a, b));
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      m.v.push_back(normalize(m.v[a] + m.v[b]));
      uint32_t i = static_cast<uint32_t>(m.v.size() - 1);
      mid[key] = i;
      return i;
    };
    for (auto& tri : f0) {
      uint32_t a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
      m.f.push_back({tri[0], a, c});
      m.f.push_back({tri[1], b, a});
      m.f.push_back({tri[2], c, b});
      m.f.push_back({a, b, c});
    }
    return m;
  }();
  return ico;
}
}  // namespace

void add_ellipsoid(Scene& s, const Vec3& centre, const Vec3& radii, uint32_t part, float bumps, uint32_t seed) {
  const Icosphere& ico = icosphere1();
  std::vector<uint32_t> id(ico.v.size());
  for (size_t i = 0; i < ico.v.size(); ++i) {
    float k = 1.0f + (bumps > 0 ? bumps * (2 * u01(hash3(seed, i, 77)) - 1) : 0.0f);
    id[i] = s.add_vertex(centre + ico.v[i] * radii * k);
  }
  for (auto& f : ico.f) s.add_triangle(id[f[0]], id[f[1]], id[f[2]], part);
}

void add_gable_roof(Scene& s, float cx, float cy, float z0, float lx, float ly, float rise, float yaw,
                    uint32_t part) {
  const float c = std::cos(yaw), sn = std::sin(yaw);
  auto at = [&](float x, float y, float z) { return Vec3(cx + c * x - sn * y, cy + sn * x + c * y, z); };
  Vec3 a = at(-lx / 2, -ly / 2, z0), b = at(lx / 2, -ly / 2, z0), cc = at(lx / 2, ly / 2, z0),
       d = at(-lx / 2, ly / 2, z0), r0 = at(-lx / 2, 0, z0 + rise), r1 = at(lx / 2, 0, z0 + rise);
  add_quad(s, a, b, r1, r0, part);
  add_quad(s, cc, d, r0, r1, part);
  uint32_t ia = s.add_vertex(a), id = s.add_vertex(d), ir0 = s.add_vertex(r0);
  s.add_triangle(ia, id, ir0, part);
  uint32_t ib = s.add_vertex(b), ic = s.add_vertex(cc), ir1 = s.add_vertex(r1);
  s.add_triangle(ib, ic, ir1, part);
}

}  // namespace comac::data::sim
