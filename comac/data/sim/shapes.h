// Triangle-mesh primitives added to a Scene: boxes, tapered boxes, cylinders, cones,
// ellipsoids, gable roofs, quads. Low-poly on purpose: a street of a few thousand objects stays
// at tens of thousands of triangles, built in milliseconds.
#pragma once
#include <cstdint>

#include "comac/data/sim/scene.h"

namespace comac::data::sim {

// Axis-aligned (then yawed about its vertical axis) box: footprint centre (cx, cy), base at z0,
// size (lx along the yawed x, ly, lz). `top` is the Part of the upper face (e.g. a roof).
void add_box(Scene& s, float cx, float cy, float z0, float lx, float ly, float lz, float yaw, uint32_t part,
             uint32_t top);
inline void add_box(Scene& s, float cx, float cy, float z0, float lx, float ly, float lz, float yaw,
                    uint32_t part) {
  add_box(s, cx, cy, z0, lx, ly, lz, yaw, part, part);
}
// A box whose top face is (tx, ty) instead of (lx, ly), shifted by `shift` along x (car cabins).
void add_tapered_box(Scene& s, float cx, float cy, float z0, float lx, float ly, float lz, float tx, float ty,
                     float shift, float yaw, uint32_t part);
// Cylinder between two points (any axis), capped.
void add_cylinder(Scene& s, const Vec3& a, const Vec3& b, float radius, int sides, uint32_t part);
// Upright cone (base centre, radius, height).
void add_cone(Scene& s, const Vec3& base, float radius, float height, int sides, uint32_t part);
// Ellipsoid from a once-subdivided icosahedron (80 faces), optionally jittered by `bumps`
// (relative radius noise, seeded) so canopies are not perfect balls.
void add_ellipsoid(Scene& s, const Vec3& centre, const Vec3& radii, uint32_t part, float bumps = 0,
                   uint32_t seed = 0);
// Gable roof over a lx x ly footprint at height z0, ridge along the yawed x, rising by `rise`.
void add_gable_roof(Scene& s, float cx, float cy, float z0, float lx, float ly, float rise, float yaw,
                    uint32_t part);
// Planar quad a-b-c-d (convex, in order).
void add_quad(Scene& s, const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, uint32_t part);

}  // namespace comac::data::sim
