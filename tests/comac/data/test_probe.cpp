// Each shift hurts what it should, measured by a fixed probe on one scene and pose: night and
// fog lower the image contrast and edge energy of the luma; fog and rain lower the number of
// LiDAR returns from real surfaces and add ignored (fog / raindrop) returns. Day values are
// the reference; the thresholds are the "degrade", with margins well inside what the
// conditions do (printed below).
#include <gtest/gtest.h>

#include <cstdio>

#include "comac/data/sim/probe.h"
#include "comac/data/sim/simulator.h"

using namespace comac;
using namespace comac::data;
using namespace comac::data::sim;

namespace {
ProbeMeasures measure(const std::string& conditions) {
  SequenceSpec spec;
  spec.name = conditions;
  spec.seed = 777;
  spec.frames = 3;
  spec.style = "town";
  spec.lidar = "synthia64";
  spec.camera = "wide";
  spec.conditions = conditions;
  SequenceSimulator sim(spec, 240, 151, s2s_classes());
  ProbeMeasures sum;
  Frame f;
  for (int64_t i = 0; i < spec.frames; ++i) {
    sim.render(i, f);
    ProbeMeasures m = probe(f);
    sum.mean_luma += m.mean_luma / spec.frames;
    sum.contrast += m.contrast / spec.frames;
    sum.edge_energy += m.edge_energy / spec.frames;
    sum.points += m.points;
    sum.labelled_points += m.labelled_points;
  }
  std::printf("  %-10s luma %.3f contrast %.3f edges %.4f points %lld surface %lld\n", conditions.c_str(),
              sum.mean_luma, sum.contrast, sum.edge_energy, static_cast<long long>(sum.points),
              static_cast<long long>(sum.labelled_points));
  return sum;
}
}  // namespace

TEST(Probe, NightAndFogDegradeTheImageFogAndRainTheCloud) {
  const ProbeMeasures day = measure("day"), night = measure("night"), fog = measure("fog"),
                      rain = measure("rain"), soft = measure("soft-rain");
  // Image.
  EXPECT_LT(night.mean_luma, 0.5 * day.mean_luma);
  EXPECT_LT(night.contrast, 0.8 * day.contrast);
  EXPECT_LT(fog.contrast, 0.7 * day.contrast);
  EXPECT_LT(fog.edge_energy, 0.7 * day.edge_energy);
  EXPECT_LT(rain.contrast, day.contrast);
  // Cloud: fewer returns from surfaces, and fog / rain returns (ignored) appear.
  EXPECT_LT(fog.labelled_points, 0.85 * day.labelled_points);
  EXPECT_LT(rain.labelled_points, 0.85 * day.labelled_points);
  EXPECT_LT(soft.labelled_points, day.labelled_points);
  EXPECT_GT(fog.points - fog.labelled_points, 100);
  EXPECT_GT(rain.points - rain.labelled_points, 100);
  EXPECT_EQ(day.points, day.labelled_points) << "a clear day has no ghost returns";
  // Not destroyed: the scene stays there.
  EXPECT_GT(fog.labelled_points, 0.3 * day.labelled_points);
  EXPECT_GT(night.contrast, 0.02);
}
