// A consumer of comac::core alone (no Embree, no CHOLMOD on its link line): builds a tiny
// source model, runs "tent" on a hand-made frame, and checks that what needs another library
// says which one. Exit 0 when every check holds.
#include <cmath>
#include <cstdio>
#include <string>

#include "comac/data/stream.h"
#include "comac/methods/method.h"
#include "comac/models/preset.h"
#include "comac/models/source_model.h"
#include "comac/version.h"
#include "tensor/error.h"
#include "tensor/random.h"

using namespace comac;

namespace {
int failures = 0;
void check(bool ok, const std::string& what) {
  std::printf("%s: %s\n", ok ? "ok" : "FAILED", what.c_str());
  failures += ok ? 0 : 1;
}

// The error `f` throws, or "" when it throws none.
template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

data::Frame hand_made_frame() {
  Rng rng(7);
  const int64_t n = 200, h = 24, w = 40;
  data::Frame f;
  f.height = h;
  f.width = w;
  f.sequence = "hand-made";
  f.image = Tensor::empty({3, h, w});
  for (int64_t i = 0; i < f.image.numel(); ++i) f.image[i] = rng.uniform();
  f.points = Tensor::empty({n, 4});
  f.pixels = IntTensor::empty({n, 2});
  for (int64_t i = 0; i < n; ++i) {
    f.points[4 * i] = rng.uniform(2, 20);
    f.points[4 * i + 1] = rng.uniform(-8, 8);
    f.points[4 * i + 2] = rng.uniform(-2, 3);
    f.points[4 * i + 3] = rng.uniform();
    f.pixels[2 * i] = static_cast<int32_t>(rng.below(h));
    f.pixels[2 * i + 1] = static_cast<int32_t>(rng.below(w));
  }
  return f;
}

bool rows_are_distributions(const Tensor& p) {
  for (int64_t i = 0; i < p.size(0); ++i) {
    double s = 0;
    for (int64_t c = 0; c < p.size(1); ++c) {
      const float v = p[i * p.size(1) + c];
      if (!(v >= 0.0f && v <= 1.0f)) return false;
      s += v;
    }
    if (std::fabs(s - 1.0) > 1e-4) return false;
  }
  return true;
}

bool same(const Tensor& a, const Tensor& b) {
  if (a.numel() != b.numel()) return false;
  for (int64_t i = 0; i < a.numel(); ++i)
    if (a[i] != b[i]) return false;
  return true;
}
}  // namespace

int main() {
  const models::Preset preset = models::parse_preset(json::parse(R"({
    "name": "tiny", "classes": "s2s",
    "net2d": {"widths": [4, 8, 8, 8], "blocks": [1, 1, 1, 1], "dropout": 0.0},
    "net3d": {"m": 4, "levels": 3, "scale": 4}, "pretrain": {"iterations": 1}
  })"), "consumer preset");
  const models::SourceModel source = models::SourceModel::create(preset, 3);
  const data::Frame frame = hand_made_frame();

  // One-pass protocol: tent's step scores the prediction made before it adapts, which is what
  // a fresh tent predicts without adapting; the frozen source model predicts the same twice.
  auto tent = methods::make_method("tent", source, json::Value(), 1);
  auto fresh = methods::make_method("tent", source, json::Value(), 1);
  auto frozen = methods::make_method("source", source, json::Value(), 1);
  const methods::FrameResult first = tent->step(frame), before = fresh->predict(frame);
  check(first.prob3d.defined() && first.prob3d.size(0) == frame.num_points(), "tent predicts every point");
  check(rows_are_distributions(first.prob3d), "tent's 3D prediction rows are distributions");
  check(same(first.prob3d, before.prob3d) && same(first.prob2d, before.prob2d),
        "tent's step scores the prediction before adapting");
  check(first.updated, "tent adapted on the frame");
  check(!same(tent->step(frame).prob3d, first.prob3d), "tent's second prediction differs after adapting");
  check(same(frozen->step(frame).prob3d, frozen->step(frame).prob3d), "the source model does not adapt");

  // What lives in another library says which one to link.
  const std::string lame = error_of([&] { methods::make_method("lame", source, json::Value(), 1); });
  check(lame.find("comac::lame") != std::string::npos, "make_method(\"lame\") names comac::lame: " + lame);
  const std::string sim = error_of([&] {
    data::Stream stream(data::builtin_stream("s2s"));
    data::Frame f;
    stream.next(f);
  });
  check(sim.find("comac::sim") != std::string::npos, "a simulated stream names comac::sim: " + sim);
  check(build_json().at("embree_isa").as_string() == "none", "results record no Embree ISA");
  std::printf("comac %s core consumer: %d failure(s)\n", version(), failures);
  return failures == 0 ? 0 : 1;
}
