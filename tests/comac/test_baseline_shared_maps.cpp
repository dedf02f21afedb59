// The baselines whose teacher (or anchor) and student read the same raw cloud voxelise and map
// it once a frame, as CoMAC does (models::Net3D::forward_on_frame_of): over a few steps the
// student builds no kernel map of its own and the donor builds one set per frame. That they
// give the same bits as two separate builds is UNetSCN.StudentOnTheTeachersVoxelsAndMapsMatchesItsOwn.
#include <gtest/gtest.h>

#include "autograd/tape.h"
#include "comac/methods/cotta/cotta_method.h"
#include "comac/methods/mmtta/mmtta_method.h"
#include "comac/methods/pslabel/pslabel_method.h"
#include "tests/comac/method_fixtures.h"

using namespace comac;
using namespace comac::methods;

namespace {
const models::SourceModel& source() {
  static const models::SourceModel src = test::tiny_source(41);
  return src;
}
// Level-0 submanifold maps the net's own cache built.
int64_t builds(const models::SourceModel& m) { return m.net3d->maps().builds(0).subm; }
constexpr int kFrames = 3;
template <class M>
void run(M& m) {
  Rng rng(5);
  for (int i = 0; i < kFrames; ++i) {
    data::Frame f = test::random_frame(rng);
    m.step(f);
    ag::tape().reset();
  }
}
}  // namespace

TEST(BaselineSharedMaps, MmttaStudentRunsOnTheSlowModelsCloud) {
  for (const char* restore : {"0", "0.01"}) {  // mmtta, mmtta_rs
    MmttaSettings s;
    s.restore = std::stod(restore);
    MmttaMethod m(source(), s, 3);
    run(m);
    EXPECT_EQ(builds(m.fast()), 0) << "restore " << restore;
    EXPECT_EQ(builds(m.slow()), kFrames) << "restore " << restore;
  }
}

TEST(BaselineSharedMaps, PslabelStudentRunsOnTheTeachersCloud) {
  PslabelMethod m(source(), PslabelSettings{});
  run(m);
  EXPECT_EQ(builds(m.student()), 0);
  EXPECT_EQ(builds(m.teacher()), kFrames);
}

// CoTTA: the anchor maps the raw cloud; the teacher predicts on it (confident frames) or on
// its rotated views (the others, which it maps itself); the student takes the raw cloud either way.
TEST(BaselineSharedMaps, CottaMapsTheRawCloudOnceWhicheverTargetItTakes) {
  for (double p_th : {0.0, 1.01}) {  // always confident; never
    CottaSettings s;
    s.p_th = p_th;
    s.rotate = {90, 180};
    CottaMethod m(source(), s, 3);
    run(m);
    EXPECT_EQ(builds(m.anchor()), kFrames) << "p_th " << p_th;
    EXPECT_EQ(builds(m.student()), 0) << "p_th " << p_th;
    // The teacher's own builds are its rotated views' only.
    EXPECT_EQ(builds(m.teacher()), p_th > 1.0 ? kFrames * 2 : 0) << "p_th " << p_th;
  }
}
