// Embree's packet kernels against single rays and the brute-force reference, with the unused
// lanes of every packet poisoned (NaN origin and direction, tnear -1, tfar +inf): whatever a
// caller leaves in an invalid lane must never reach Embree. Before Scene disabled such lanes
// itself, this test aborted in Embree's assertions under sse2, sse4.2, avx and avx2 (and
// passed under avx512, the path the CI hosts took). CTest runs this file and the simulator's tests once
// per Embree ISA (COMAC_EMBREE_ISA, see tests/CMakeLists.txt); an ISA this CPU cannot run
// skips the whole run.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>

#include "comac/data/sim/scene.h"
#include "tensor/error.h"
#include "tensor/random.h"

using namespace comac;
using namespace comac::data;
using namespace comac::data::sim;

namespace {

// Skips every test of the process when the Embree ISA asked for is not on this CPU.
class EmbreeIsaEnvironment : public ::testing::Environment {
 public:
  void SetUp() override {
    const std::string isa = embree_isa();
    if (!embree_isa_supported(isa)) GTEST_SKIP() << "this CPU cannot run Embree's " << isa << " kernels";
  }
};
[[maybe_unused]] ::testing::Environment* const kIsaEnvironment =
    ::testing::AddGlobalTestEnvironment(new EmbreeIsaEnvironment);

// A box of 12 triangles (a house) and a ground quad: rays from outside hit, miss or graze it.
Scene box_scene() {
  Scene s;
  Part wall;
  wall.fine = FineClass::Building;
  Part ground;
  ground.fine = FineClass::Road;
  const uint32_t pw = s.add_part(wall), pg = s.add_part(ground);
  const float x0 = 8, x1 = 14, y0 = -3, y1 = 4, z0 = 0, z1 = 5;
  uint32_t v[8];
  for (int i = 0; i < 8; ++i) v[i] = s.add_vertex(Vec3(i & 1 ? x1 : x0, i & 2 ? y1 : y0, i & 4 ? z1 : z0));
  const int faces[6][4] = {{0, 1, 3, 2}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 3, 7, 5}};
  for (auto& f : faces) {
    s.add_triangle(v[f[0]], v[f[1]], v[f[2]], pw);
    s.add_triangle(v[f[0]], v[f[2]], v[f[3]], pw);
  }
  const uint32_t g0 = s.add_vertex(Vec3(-50, -50, -0.5f)), g1 = s.add_vertex(Vec3(50, -50, -0.5f));
  const uint32_t g2 = s.add_vertex(Vec3(50, 50, -0.5f)), g3 = s.add_vertex(Vec3(-50, 50, -0.5f));
  s.add_triangle(g0, g1, g2, pg);
  s.add_triangle(g0, g2, g3, pg);
  s.commit();
  return s;
}

// Lane k's ray: from the origin towards the box, the ground or the sky.
void set_lane(RayPacket16& p, int k, Rng& rng) {
  const Vec3 o(0, 0, 1.5f);
  const Vec3 d = normalize(Vec3(1, rng.uniform(-0.8f, 0.8f), rng.uniform(-0.4f, 0.6f)));
  p.ox[k] = o.x, p.oy[k] = o.y, p.oz[k] = o.z;
  p.dx[k] = d.x, p.dy[k] = d.y, p.dz[k] = d.z;
  p.tnear[k] = 0.05f;
  p.tfar[k] = 200.0f;
  p.valid[k] = true;
}

void poison_lane(RayPacket16& p, int k) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  p.ox[k] = p.oy[k] = p.oz[k] = p.dx[k] = p.dy[k] = p.dz[k] = nan;
  p.tfar[k] = std::numeric_limits<float>::infinity();
  p.tnear[k] = -1.0f;
  p.valid[k] = false;
}

}  // namespace

// Valid-lane patterns: all, none, one at either end, alternating, one half (the AVX2 path
// traces a 16-wide packet as two 8-wide halves), random.
TEST(EmbreePackets, PoisonedUnusedLanesAreNeverTraced) {
  const Scene scene = box_scene();
  Rng rng(11);
  std::vector<uint32_t> masks = {0xFFFFu, 0x0000u, 0x0001u, 0x8000u, 0x5555u, 0x00FFu, 0xFF00u};
  for (int r = 0; r < 24; ++r) masks.push_back(static_cast<uint32_t>(rng.uniform(0.0f, 65536.0f)) & 0xFFFFu);
  int hits_checked = 0, misses_checked = 0, shadows_checked = 0;
  for (uint32_t mask : masks) {
    RayPacket16 p{};
    for (int k = 0; k < 16; ++k) {
      if (mask >> k & 1)
        set_lane(p, k, rng);
      else
        poison_lane(p, k);
    }
    Hit hits[16];
    bool got[16], blocked[16];
    scene.intersect16(p, hits, got);
    scene.occluded16(p, blocked);
    for (int k = 0; k < 16; ++k) {
      if (!p.valid[k]) {
        EXPECT_FALSE(got[k]) << "mask " << mask << " lane " << k;
        EXPECT_FALSE(blocked[k]) << "mask " << mask << " lane " << k;
        continue;
      }
      const Vec3 o(p.ox[k], p.oy[k], p.oz[k]), d(p.dx[k], p.dy[k], p.dz[k]);
      Hit ref, one;
      const bool want = scene.intersect_reference(o, d, p.tnear[k], p.tfar[k], &ref);
      ASSERT_EQ(got[k], want) << "mask " << mask << " lane " << k;
      ASSERT_EQ(scene.intersect(o, d, p.tnear[k], p.tfar[k], &one), want);
      EXPECT_EQ(blocked[k], want) << "occlusion agrees with the closest hit, mask " << mask << " lane " << k;
      EXPECT_EQ(scene.occluded(o, d, p.tnear[k], p.tfar[k]), want);
      ++shadows_checked;
      if (!want) {
        ++misses_checked;
        continue;
      }
      EXPECT_NEAR(hits[k].t, ref.t, 1e-4f * ref.t) << "mask " << mask << " lane " << k;
      EXPECT_EQ(hits[k].part, ref.part);
      EXPECT_EQ(one.prim, hits[k].prim);
      EXPECT_LE(dot(hits[k].normal, d), 0.0f) << "the normal faces the ray";
      ++hits_checked;
    }
  }
  EXPECT_GT(hits_checked, 100);
  EXPECT_GT(misses_checked, 20);
  EXPECT_GT(shadows_checked, 150);
}

// A fresh packet: every lane invalid, zero, or poisoned when the tests ask for it.
TEST(EmbreePackets, NewPacketHasNoValidLane) {
  const RayPacket16 p = new_ray_packet();
  const char* poison = std::getenv("COMAC_SIM_POISON_RAYS");
  const bool poisoned = poison && std::string(poison) == "1";
  for (int k = 0; k < 16; ++k) {
    EXPECT_FALSE(p.valid[k]);
    EXPECT_EQ(p.tnear[k], poisoned ? -1.0f : 0.0f);
    EXPECT_EQ(std::isnan(p.dx[k]), poisoned);
  }
}

TEST(EmbreeIsa, UnknownNameIsAnErrorNamingTheChoices) {
  const char* before = std::getenv("COMAC_EMBREE_ISA");
  const std::string saved = before ? before : "";
  setenv("COMAC_EMBREE_ISA", "avx3", 1);
  try {
    embree_isa();
    ADD_FAILURE() << "no error for COMAC_EMBREE_ISA=avx3";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'avx3'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("sse4.2"), std::string::npos) << e.what();
  }
  if (before)
    setenv("COMAC_EMBREE_ISA", saved.c_str(), 1);
  else
    unsetenv("COMAC_EMBREE_ISA");
  EXPECT_TRUE(embree_isa_supported("default"));
  EXPECT_TRUE(embree_isa_supported("sse2")) << "every x86-64 CPU has SSE2";
}
