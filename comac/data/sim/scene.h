// Scene: the triangles of one generated street, their Parts and light sources, in one Embree 3
// BVH that the LiDAR and the camera share. Built once per sequence (the scene is static; the ego
// vehicle moves through it).
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "comac/data/sim/part.h"
#include "comac/data/sim/vec.h"

namespace comac::data::sim {

struct Lamp {   // a street light: a downward point light, on at night
  Vec3 position;
  Vec3 colour;  // linear radiant intensity (W/sr-like units of the shading model)
};

struct Hit {
  float t = 0;         // ray parameter (distance in units of |direction|)
  uint32_t prim = 0;   // triangle index
  uint32_t part = 0;   // Part index
  Vec3 normal;         // unit geometric normal, facing the ray
};

// 16 rays traced together (a 4 x 4 pixel tile, or 16 shadow rays): Embree's packet kernels
// share the traversal of coherent rays. Only the lanes marked valid are read: Scene hands
// Embree a disabled ray (tnear 0, tfar -inf, unit direction) in every other lane, whatever
// this packet holds there, since some of Embree's ISA paths look at all 16 lanes.
struct RayPacket16 {
  float ox[16], oy[16], oz[16], dx[16], dy[16], dz[16], tnear[16], tfar[16];
  bool valid[16];
};

// A packet with every lane invalid and zero. With COMAC_SIM_POISON_RAYS=1 in the environment
// (the tests' per-ISA runs) origins and directions are NaN, tnear -1 and tfar +inf instead: a
// lane that reached Embree so (tnear <= tfar, so not disabled) trips its assertions on every
// ISA path that reads all lanes, and a field the caller forgets to set fails loudly.
RayPacket16 new_ray_packet();

// The Embree instruction set: COMAC_EMBREE_ISA (sse2, sse4.2, avx, avx2, avx512) selects it
// for the process, unset or "default" lets Embree take the best this CPU has. An unknown name
// or one this CPU lacks is a comac::Error when the first scene is built.
std::string embree_isa();                 // what was asked: "default" when unset
bool embree_isa_supported(const std::string& isa);  // this CPU can run it (the default always)

class Scene {
 public:
  Scene();
  ~Scene();
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;
  Scene(Scene&&) noexcept;
  Scene& operator=(Scene&&) noexcept;

  // ---- building (before commit) ----
  uint32_t add_part(const Part& part);
  Part& edit_part(uint32_t i);  // before commit only
  uint32_t add_vertex(const Vec3& v);
  void add_triangle(uint32_t a, uint32_t b, uint32_t c, uint32_t part);
  void add_lamp(const Lamp& lamp) { lamps_.push_back(lamp); }
  // Builds the BVH (high quality: the scene is traced many times). No edits afterwards.
  void commit();

  // ---- queries (after commit; thread-safe) ----
  bool intersect(const Vec3& origin, const Vec3& dir, float tnear, float tfar, Hit* hit) const;
  bool occluded(const Vec3& origin, const Vec3& dir, float tnear, float tfar) const;
  // Packet versions: got[k] / blocked[k] false for invalid rays.
  void intersect16(const RayPacket16& rays, Hit* hits, bool* got) const;
  void occluded16(const RayPacket16& rays, bool* blocked) const;
  // The same closest hit by brute force over every triangle (Moller-Trumbore, double): the
  // independent reference the tests hold Embree to.
  bool intersect_reference(const Vec3& origin, const Vec3& dir, float tnear, float tfar, Hit* hit) const;

  const Part& part(uint32_t i) const { return parts_[i]; }
  const std::vector<Part>& parts() const { return parts_; }
  uint32_t triangle_part(uint32_t prim) const { return tri_part_[prim]; }
  const std::vector<Lamp>& lamps() const { return lamps_; }
  size_t num_triangles() const { return tri_part_.size(); }
  size_t num_vertices() const { return vertices_.size(); }
  bool committed() const { return committed_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::vector<Vec3> vertices_;
  std::vector<uint32_t> indices_;
  std::vector<uint32_t> tri_part_;
  std::vector<Part> parts_;
  std::vector<Lamp> lamps_;
  bool committed_ = false;
};

}  // namespace comac::data::sim
