#include "comac/data/sim/scene.h"

#include <embree3/rtcore.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <mutex>
#include <string>

#include "tensor/error.h"
#include "tensor/threads.h"

namespace comac::data::sim {

namespace {

constexpr const char* kEmbreeIsas[] = {"sse2", "sse4.2", "avx", "avx2", "avx512"};

std::string known_isas() {
  std::string s = "default";
  for (const char* i : kEmbreeIsas) s += std::string(", ") + i;
  return s;
}

// Embree's configuration string for `isa` ("default": Embree's own choice).
std::string device_config(const std::string& isa, int threads) {
  // Embree's own builder threads: as many as comac uses; no pinning on a shared machine.
  std::string config = "threads=" + std::to_string(threads) + ",set_affinity=0,verbose=0";
  if (isa != "default") config += ",isa=" + isa;
  return config;
}

// One Embree device for the process (creating one per scene would spawn thread pools).
RTCDevice shared_device() {
  static RTCDevice device = [] {
    const std::string isa = embree_isa();
    COMAC_CHECK(embree_isa_supported(isa), "COMAC_EMBREE_ISA=", isa, ": this CPU cannot run Embree's ", isa,
                " kernels");
    RTCDevice d = rtcNewDevice(device_config(isa, num_threads()).c_str());
    if (!d) throw Error(str("Embree: cannot create a device for ISA ", isa, " (error ", rtcGetDeviceError(nullptr), ")"));
    return d;
  }();
  return device;
}

void check_device(const char* what) {
  RTCError e = rtcGetDeviceError(shared_device());
  COMAC_CHECK(e == RTC_ERROR_NONE, "Embree: ", what, " failed with error code ", static_cast<int>(e));
}

}  // namespace

std::string embree_isa() {
  const char* v = std::getenv("COMAC_EMBREE_ISA");
  if (!v || !*v) return "default";
  const std::string isa = v;
  bool known = isa == "default";
  for (const char* i : kEmbreeIsas) known = known || isa == i;
  COMAC_CHECK(known, "COMAC_EMBREE_ISA='", isa, "': expected one of ", known_isas());
  return isa;
}

bool embree_isa_supported(const std::string& isa) {
  if (isa == "default") return true;
  // Embree itself knows which kernels this CPU runs: a device for an ISA it lacks fails with
  // RTC_ERROR_UNSUPPORTED_CPU.
  RTCDevice d = rtcNewDevice(device_config(isa, 1).c_str());
  if (!d) return false;
  rtcReleaseDevice(d);
  return true;
}

RayPacket16 new_ray_packet() {
  static const bool poison = [] {
    const char* v = std::getenv("COMAC_SIM_POISON_RAYS");
    return v && std::string(v) == "1";
  }();
  RayPacket16 p{};
  if (poison) {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (int k = 0; k < 16; ++k) {
      p.ox[k] = p.oy[k] = p.oz[k] = p.dx[k] = p.dy[k] = p.dz[k] = nan;
      p.tfar[k] = std::numeric_limits<float>::infinity();
      p.tnear[k] = -1.0f;
    }
  }
  return p;
}

struct Scene::Impl {
  RTCScene scene = nullptr;
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
  }
};

Scene::Scene() : impl_(std::make_unique<Impl>()) {}
Scene::~Scene() = default;
Scene::Scene(Scene&&) noexcept = default;
Scene& Scene::operator=(Scene&&) noexcept = default;

uint32_t Scene::add_part(const Part& part) {
  COMAC_CHECK(!committed_, "Scene::add_part after commit");
  parts_.push_back(part);
  return static_cast<uint32_t>(parts_.size() - 1);
}

Part& Scene::edit_part(uint32_t i) {
  COMAC_CHECK(!committed_ && i < parts_.size(), "Scene::edit_part ", i, (committed_ ? " after commit" : " out of range"));
  return parts_[i];
}

uint32_t Scene::add_vertex(const Vec3& v) {
  COMAC_CHECK(!committed_, "Scene::add_vertex after commit");
  COMAC_CHECK(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z), "Scene: non-finite vertex (",
              v.x, ", ", v.y, ", ", v.z, ")");
  vertices_.push_back(v);
  return static_cast<uint32_t>(vertices_.size() - 1);
}

void Scene::add_triangle(uint32_t a, uint32_t b, uint32_t c, uint32_t part) {
  COMAC_CHECK(!committed_, "Scene::add_triangle after commit");
  COMAC_CHECK(a < vertices_.size() && b < vertices_.size() && c < vertices_.size() && part < parts_.size(),
              "Scene: triangle (", a, ", ", b, ", ", c, ") part ", part, " out of range");
  indices_.insert(indices_.end(), {a, b, c});
  tri_part_.push_back(part);
}

void Scene::commit() {
  COMAC_CHECK(!committed_, "Scene::commit twice");
  COMAC_CHECK(!tri_part_.empty(), "Scene::commit: no triangles");
  RTCDevice dev = shared_device();
  impl_->scene = rtcNewScene(dev);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geom = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetGeometryBuildQuality(geom, RTC_BUILD_QUALITY_HIGH);
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                         3 * sizeof(float), vertices_.size()));
  auto* ib = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                            3 * sizeof(uint32_t), tri_part_.size()));
  check_device("allocating the geometry buffers");
  for (size_t i = 0; i < vertices_.size(); ++i) {
    vb[3 * i] = vertices_[i].x;
    vb[3 * i + 1] = vertices_[i].y;
    vb[3 * i + 2] = vertices_[i].z;
  }
  std::memcpy(ib, indices_.data(), indices_.size() * sizeof(uint32_t));
  rtcCommitGeometry(geom);
  rtcAttachGeometry(impl_->scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(impl_->scene);
  check_device("building the BVH");
  committed_ = true;
}

bool Scene::intersect(const Vec3& o, const Vec3& d, float tnear, float tfar, Hit* hit) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh{};
  rh.ray.org_x = o.x, rh.ray.org_y = o.y, rh.ray.org_z = o.z;
  rh.ray.dir_x = d.x, rh.ray.dir_y = d.y, rh.ray.dir_z = d.z;
  rh.ray.tnear = tnear;
  rh.ray.tfar = tfar;
  rh.ray.time = 0;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
  hit->t = rh.ray.tfar;
  hit->prim = rh.hit.primID;
  hit->part = tri_part_[rh.hit.primID];
  Vec3 n = normalize(Vec3(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z));
  hit->normal = dot(n, d) > 0 ? -n : n;
  return true;
}

bool Scene::occluded(const Vec3& o, const Vec3& d, float tnear, float tfar) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay ray{};
  ray.org_x = o.x, ray.org_y = o.y, ray.org_z = o.z;
  ray.dir_x = d.x, ray.dir_y = d.y, ray.dir_z = d.z;
  ray.tnear = tnear;
  ray.tfar = tfar;
  ray.time = 0;
  ray.mask = 0xFFFFFFFFu;
  ray.id = 0;
  ray.flags = 0;
  rtcOccluded1(impl_->scene, &ctx, &ray);
  return ray.tfar < 0;  // Embree sets tfar = -inf on a hit
}

namespace {
// Every lane of the Embree packet is defined: a valid lane is the caller's ray, any other a
// disabled one (tnear 0 > tfar -inf, unit direction, zero origin). Debian's Embree checks its
// assertions, and its AVX2 path for 16-wide packets reads lanes the valid mask turns off.
void fill_packet(RTCRay16& ray, int* valid, const RayPacket16& rays) {
  for (int k = 0; k < 16; ++k) {
    const bool on = rays.valid[k];
    valid[k] = on ? -1 : 0;
    ray.org_x[k] = on ? rays.ox[k] : 0.0f;
    ray.org_y[k] = on ? rays.oy[k] : 0.0f;
    ray.org_z[k] = on ? rays.oz[k] : 0.0f;
    ray.dir_x[k] = on ? rays.dx[k] : 0.0f;
    ray.dir_y[k] = on ? rays.dy[k] : 0.0f;
    ray.dir_z[k] = on ? rays.dz[k] : 1.0f;
    ray.tnear[k] = on ? rays.tnear[k] : 0.0f;
    ray.tfar[k] = on ? rays.tfar[k] : -std::numeric_limits<float>::infinity();
    ray.time[k] = 0;
    ray.mask[k] = 0xFFFFFFFFu;
    ray.id[k] = static_cast<unsigned>(k);
    ray.flags[k] = 0;
  }
}
}  // namespace

void Scene::intersect16(const RayPacket16& rays, Hit* hits, bool* got) const {
  alignas(64) RTCRayHit16 rh{};
  alignas(64) int valid[16];
  fill_packet(rh.ray, valid, rays);
  for (int k = 0; k < 16; ++k) {
    rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID[k] = RTC_INVALID_GEOMETRY_ID;
  }
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcIntersect16(valid, impl_->scene, &ctx, &rh);
  for (int k = 0; k < 16; ++k) {
    got[k] = rays.valid[k] && rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
    if (!got[k]) continue;
    Hit& h = hits[k];
    h.t = rh.ray.tfar[k];
    h.prim = rh.hit.primID[k];
    h.part = tri_part_[h.prim];
    Vec3 n = normalize(Vec3(rh.hit.Ng_x[k], rh.hit.Ng_y[k], rh.hit.Ng_z[k]));
    h.normal = dot(n, Vec3(rays.dx[k], rays.dy[k], rays.dz[k])) > 0 ? -n : n;
  }
}

void Scene::occluded16(const RayPacket16& rays, bool* blocked) const {
  alignas(64) RTCRay16 ray{};
  alignas(64) int valid[16];
  fill_packet(ray, valid, rays);
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcOccluded16(valid, impl_->scene, &ctx, &ray);
  for (int k = 0; k < 16; ++k) blocked[k] = rays.valid[k] && ray.tfar[k] < 0;
}

bool Scene::intersect_reference(const Vec3& o, const Vec3& d, float tnear, float tfar, Hit* hit) const {
  double best = tfar;
  int64_t best_i = -1;
  const double ox = o.x, oy = o.y, oz = o.z, dx = d.x, dy = d.y, dz = d.z;
  for (size_t i = 0; i < tri_part_.size(); ++i) {
    const Vec3& a = vertices_[indices_[3 * i]];
    const Vec3& b = vertices_[indices_[3 * i + 1]];
    const Vec3& c = vertices_[indices_[3 * i + 2]];
    double e1x = b.x - a.x, e1y = b.y - a.y, e1z = b.z - a.z;
    double e2x = c.x - a.x, e2y = c.y - a.y, e2z = c.z - a.z;
    double px = dy * e2z - dz * e2y, py = dz * e2x - dx * e2z, pz = dx * e2y - dy * e2x;
    double det = e1x * px + e1y * py + e1z * pz;
    if (std::fabs(det) < 1e-14) continue;
    double inv = 1.0 / det;
    double tx = ox - a.x, ty = oy - a.y, tz = oz - a.z;
    double u = (tx * px + ty * py + tz * pz) * inv;
    if (u < 0 || u > 1) continue;
    double qx = ty * e1z - tz * e1y, qy = tz * e1x - tx * e1z, qz = tx * e1y - ty * e1x;
    double v = (dx * qx + dy * qy + dz * qz) * inv;
    if (v < 0 || u + v > 1) continue;
    double t = (e2x * qx + e2y * qy + e2z * qz) * inv;
    if (t > tnear && t < best) {
      best = t;
      best_i = static_cast<int64_t>(i);
    }
  }
  if (best_i < 0) return false;
  const Vec3& a = vertices_[indices_[3 * best_i]];
  const Vec3& b = vertices_[indices_[3 * best_i + 1]];
  const Vec3& c = vertices_[indices_[3 * best_i + 2]];
  Vec3 n = normalize(cross(b - a, c - a));
  hit->t = static_cast<float>(best);
  hit->prim = static_cast<uint32_t>(best_i);
  hit->part = tri_part_[best_i];
  hit->normal = dot(n, d) > 0 ? -n : n;
  return true;
}

}  // namespace comac::data::sim
