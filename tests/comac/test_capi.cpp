// The C API (comac/capi/comac.h) against the C++ Method it wraps: the same frame built by hand
// (pixels projected here, by the pinhole formula, not by the library) gives bitwise the same
// probabilities; labels are their argmax; state round-trips; every misuse is an error code with
// a message naming the problem.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "comac/capi/comac.h"
#include "comac/methods/method.h"
#include "tests/comac/method_fixtures.h"
#include "tests/support/test_support.h"

using namespace comac;

namespace {

constexpr int kH = 24, kW = 40, kC = 11;
constexpr double kF = 20.0, kCx = 20.0, kCy = 12.0;
// A pinhole camera looking along the LiDAR's x axis: camera x = -y, y = -z, z = x.
const float kP[12] = {20, 0, 20, 0, 0, 20, 12, 0, 0, 0, 1, 0};
const float kTr[12] = {0, -1, 0, 0, 0, 0, -1, 0, 1, 0, 0, 0};

struct SensorData {
  std::vector<float> points;  // [n, 4]
  std::vector<float> image;   // [H, W, 3]
  int64_t n = 0;
};

// Points ahead, beside and behind the sensor (some out of view), a random image.
SensorData sensor_data(uint64_t seed, int64_t n = 240) {
  Rng rng(seed);
  SensorData s;
  s.n = n;
  for (int64_t i = 0; i < n; ++i) {
    s.points.push_back(static_cast<float>(rng.uniform(-6, 20)));
    s.points.push_back(static_cast<float>(rng.uniform(-12, 12)));
    s.points.push_back(static_cast<float>(rng.uniform(-3, 3)));
    s.points.push_back(static_cast<float>(rng.uniform()));
  }
  for (int64_t i = 0; i < kH * kW * 3; ++i) s.image.push_back(static_cast<float>(rng.uniform()));
  return s;
}

// The reference frame: the points in view by the pinhole formula, the image made planar.
data::Frame reference_frame(const SensorData& s, std::vector<int64_t>& in_view, bool image = true) {
  std::vector<int32_t> pix;
  in_view.clear();
  for (int64_t i = 0; i < s.n; ++i) {
    const double x = s.points[4 * i], y = s.points[4 * i + 1], z = s.points[4 * i + 2];
    if (!(x > 0)) continue;
    const double u = (kCx * x - kF * y) / x, v = (kCy * x - kF * z) / x;
    if (!(u > 0 && u < kW && v > 0 && v < kH)) continue;
    in_view.push_back(i);
    pix.push_back(static_cast<int32_t>(std::floor(v)));
    pix.push_back(static_cast<int32_t>(std::floor(u)));
  }
  data::Frame f;
  f.height = kH;
  f.width = kW;
  const int64_t m = static_cast<int64_t>(in_view.size());
  f.points = Tensor::empty({m, 4});
  f.pixels = IntTensor::empty({m, 2});
  for (int64_t j = 0; j < m; ++j) {
    for (int k = 0; k < 4; ++k) f.points[4 * j + k] = s.points[4 * in_view[j] + k];
    f.pixels[2 * j] = pix[2 * j];
    f.pixels[2 * j + 1] = pix[2 * j + 1];
  }
  if (image) {
    f.image = Tensor::empty({3, kH, kW});
    for (int64_t r = 0; r < kH; ++r)
      for (int64_t c = 0; c < kW; ++c)
        for (int64_t ch = 0; ch < 3; ++ch) f.image[(ch * kH + r) * kW + c] = s.image[(r * kW + c) * 3 + ch];
  }
  return f;
}

struct Readout {
  std::vector<float> fused, p2d, p3d;
  std::vector<int32_t> labels;
};

Readout read(comac_adapter* a, int64_t n, bool image = true) {
  Readout r;
  r.fused.resize(n * kC);
  r.p3d.resize(n * kC);
  r.labels.resize(n);
  EXPECT_EQ(comac_adapter_probabilities(a, COMAC_MODALITY_FUSED, r.fused.data(), n, kC), COMAC_OK)
      << comac_last_error(a);
  EXPECT_EQ(comac_adapter_probabilities(a, COMAC_MODALITY_3D, r.p3d.data(), n, kC), COMAC_OK) << comac_last_error(a);
  if (image) {
    r.p2d.resize(n * kC);
    EXPECT_EQ(comac_adapter_probabilities(a, COMAC_MODALITY_2D, r.p2d.data(), n, kC), COMAC_OK)
        << comac_last_error(a);
  }
  EXPECT_EQ(comac_adapter_labels(a, COMAC_MODALITY_FUSED, r.labels.data(), n), COMAC_OK) << comac_last_error(a);
  return r;
}

// The C API's n x C rows against the reference's rows of the points in view; zeros elsewhere.
void expect_rows(const std::vector<float>& got, const Tensor& ref, const std::vector<int64_t>& in_view, int64_t n,
                 const char* what) {
  std::vector<float> want(n * kC, 0.0f);
  for (size_t j = 0; j < in_view.size(); ++j)
    for (int c = 0; c < kC; ++c) want[in_view[j] * kC + c] = ref[j * kC + c];
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < want.size(); ++i)
    ASSERT_EQ(std::memcmp(&got[i], &want[i], sizeof(float)), 0) << what << " entry " << i;
}

class CApi : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::temp_dir("capi");
    ckpt_ = dir_ + "/source.ckpt";
    source_ = test::tiny_source(3);
    source_.save(ckpt_);
  }
  comac_adapter* create(const char* method, const char* settings = nullptr, uint64_t seed = 5) {
    comac_adapter* a = nullptr;
    EXPECT_EQ(comac_adapter_create(ckpt_.c_str(), method, settings, seed, &a), COMAC_OK) << comac_last_error(nullptr);
    return a;
  }
  comac_status push(comac_adapter* a, const SensorData& s, bool image = true) {
    return comac_adapter_push_frame(a, s.points.data(), s.n, 4, image ? s.image.data() : nullptr, kH, kW, kP, kTr);
  }
  std::string dir_, ckpt_;
  models::SourceModel source_;
};

// Steps two frames through the C API and through the C++ method on the hand-built frames.
void expect_matches_method(CApi* t, comac_adapter* a, methods::Method& ref, bool image, uint64_t seed) {
  for (int k = 0; k < 2; ++k) {
    const SensorData s = sensor_data(seed + k);
    std::vector<int64_t> in_view;
    const data::Frame f = reference_frame(s, in_view, image);
    ASSERT_GT(in_view.size(), 20u);
    ASSERT_LT(static_cast<int64_t>(in_view.size()), s.n);  // some points out of view
    ASSERT_EQ(comac_adapter_push_frame(a, s.points.data(), s.n, 4, image ? s.image.data() : nullptr, kH, kW, kP, kTr),
              COMAC_OK)
        << comac_last_error(a);
    ASSERT_EQ(comac_adapter_step(a), COMAC_OK) << comac_last_error(a);
    const methods::FrameResult want = ref.step(f);
    const Readout got = read(a, s.n, image);
    expect_rows(got.p3d, want.prob3d, in_view, s.n, "3D");
    if (image) expect_rows(got.p2d, want.prob2d, in_view, s.n, "2D");
    // Fused by hand: the mean of the modalities (the 3D alone without image).
    Tensor fused = want.prob3d.clone();
    if (image)
      for (int64_t i = 0; i < fused.numel(); ++i) fused[i] = 0.5f * (want.prob2d[i] + want.prob3d[i]);
    expect_rows(got.fused, fused, in_view, s.n, "fused");
    std::vector<int32_t> labels(s.n, COMAC_LABEL_NONE);
    for (size_t j = 0; j < in_view.size(); ++j) {
      int best = 0;
      for (int c = 1; c < kC; ++c)
        if (fused[j * kC + c] > fused[j * kC + best]) best = c;
      labels[in_view[j]] = best;
    }
    EXPECT_EQ(got.labels, labels);
  }
  (void)t;
}

TEST_F(CApi, StepMatchesTheMethodOnTheSameFrameBitwise) {
  for (const char* method : {"tent", "comac"}) {
    SCOPED_TRACE(method);
    comac_adapter* a = create(method);
    ASSERT_NE(a, nullptr);
    EXPECT_EQ(comac_adapter_num_classes(a), kC);
    auto ref = methods::make_method(method, source_, json::Value(), 5);
    expect_matches_method(this, a, *ref, true, 11);
    comac_adapter_destroy(a);
  }
}

TEST_F(CApi, WithoutImageTheFusedPredictionIsThe3DOneAnd2DIsAnError) {
  comac_adapter* a = create("tent");
  auto ref = methods::make_method("tent", source_, json::Value(), 5);
  expect_matches_method(this, a, *ref, false, 21);
  std::vector<float> p(sensor_data(22).n * kC);
  EXPECT_EQ(comac_adapter_probabilities(a, COMAC_MODALITY_2D, p.data(), sensor_data(22).n, kC),
            COMAC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(comac_last_error(a)).find("without an image"), std::string::npos) << comac_last_error(a);
  comac_adapter_destroy(a);
}

TEST_F(CApi, SettingsReachTheMethodInBothForms) {
  const SensorData s1 = sensor_data(31), s2 = sensor_data(32);
  json::Value lr = json::Value::object();
  lr["lr"] = 0.05;
  for (const char* settings : {"tent.lr=0.05", R"({"tent": {"lr": 0.05}})"}) {
    SCOPED_TRACE(settings);
    comac_adapter* a = create("tent", settings);
    ASSERT_NE(a, nullptr);
    auto ref = methods::make_method("tent", source_, lr, 5);
    expect_matches_method(this, a, *ref, true, 31);
    comac_adapter_destroy(a);
  }
  // The default learning rate gives another second prediction: the setting is not a no-op.
  comac_adapter* fast = create("tent", "tent.lr=0.05");
  comac_adapter* plain = create("tent");
  for (comac_adapter* a : {fast, plain}) {
    ASSERT_EQ(push(a, s1), COMAC_OK);
    ASSERT_EQ(comac_adapter_step(a), COMAC_OK);
    ASSERT_EQ(push(a, s2), COMAC_OK);
    ASSERT_EQ(comac_adapter_predict(a), COMAC_OK);
  }
  EXPECT_NE(read(fast, s2.n).fused, read(plain, s2.n).fused);
  comac_adapter_destroy(fast);
  comac_adapter_destroy(plain);
}

TEST_F(CApi, StepPredictsBeforeAdaptingAndPredictDoesNotAdapt) {
  comac_adapter* a = create("tent");
  const SensorData s = sensor_data(41);
  ASSERT_EQ(push(a, s), COMAC_OK);
  ASSERT_EQ(comac_adapter_predict(a), COMAC_OK);
  const Readout before = read(a, s.n);
  ASSERT_EQ(comac_adapter_predict(a), COMAC_OK);
  EXPECT_EQ(read(a, s.n).fused, before.fused);  // predict leaves the weights alone
  ASSERT_EQ(comac_adapter_step(a), COMAC_OK);
  EXPECT_EQ(read(a, s.n).fused, before.fused);  // step reports the prediction before adapting
  ASSERT_EQ(comac_adapter_predict(a), COMAC_OK);
  EXPECT_NE(read(a, s.n).fused, before.fused);  // then it adapted
  comac_adapter_destroy(a);
}

TEST_F(CApi, SavedStateContinuesBitIdenticallyInAFreshAdapter) {
  const std::string state = dir_ + "/state.ckpt";
  comac_adapter* a = create("comac");
  ASSERT_EQ(push(a, sensor_data(51)), COMAC_OK);
  ASSERT_EQ(comac_adapter_step(a), COMAC_OK);
  ASSERT_EQ(comac_adapter_save_state(a, state.c_str()), COMAC_OK) << comac_last_error(a);
  comac_adapter* b = create("comac");
  ASSERT_EQ(comac_adapter_load_state(b, state.c_str()), COMAC_OK) << comac_last_error(b);
  comac_adapter* fresh = create("comac");  // without the state: the check can fail
  for (uint64_t k = 52; k < 54; ++k) {
    const SensorData s = sensor_data(k);
    for (comac_adapter* x : {a, b, fresh}) {
      ASSERT_EQ(push(x, s), COMAC_OK);
      ASSERT_EQ(comac_adapter_step(x), COMAC_OK);
    }
    const Readout ra = read(a, s.n), rb = read(b, s.n), rf = read(fresh, s.n);
    EXPECT_EQ(std::memcmp(ra.fused.data(), rb.fused.data(), ra.fused.size() * sizeof(float)), 0) << "frame " << k;
    EXPECT_EQ(ra.labels, rb.labels);
    EXPECT_NE(ra.fused, rf.fused) << "frame " << k;
  }
  for (comac_adapter* x : {a, b, fresh}) comac_adapter_destroy(x);
}

TEST_F(CApi, PointsOutOfViewGetNoLabelAndAFrameWithNoneInViewIsNotAdaptedOn) {
  comac_adapter* a = create("tent");
  SensorData behind = sensor_data(61, 30);
  for (int64_t i = 0; i < behind.n; ++i) behind.points[4 * i] = -1.0f - i;
  ASSERT_EQ(push(a, behind), COMAC_OK);
  ASSERT_EQ(comac_adapter_step(a), COMAC_OK) << comac_last_error(a);
  const Readout r = read(a, behind.n);
  EXPECT_EQ(r.labels, std::vector<int32_t>(behind.n, COMAC_LABEL_NONE));
  EXPECT_EQ(r.fused, std::vector<float>(behind.n * kC, 0.0f));
  // The weights did not move: the next frame predicts as a fresh adapter's.
  comac_adapter* fresh = create("tent");
  const SensorData s = sensor_data(62);
  for (comac_adapter* x : {a, fresh}) {
    ASSERT_EQ(push(x, s), COMAC_OK);
    ASSERT_EQ(comac_adapter_predict(x), COMAC_OK);
  }
  EXPECT_EQ(read(a, s.n).fused, read(fresh, s.n).fused);
  comac_adapter_destroy(a);
  comac_adapter_destroy(fresh);
}

// Expects status `want` and a last error on `a` (NULL: the thread's) containing `needle`.
void expect_error(comac_status got, comac_status want, const comac_adapter* a, const std::string& needle) {
  const char* message = comac_last_error(a);
  EXPECT_EQ(got, want) << message;
  EXPECT_NE(std::string(message).find(needle), std::string::npos) << "'" << message << "' lacks '" << needle << "'";
}

TEST_F(CApi, AsyncStepsPredictAtOnceAndAdaptInTheBackground) {
  comac_adapter* a = create("tent");
  comac_adapter* fresh = create("tent");  // never adapts: the source weights
  ASSERT_EQ(comac_adapter_set_async(a, 1), COMAC_OK) << comac_last_error(a);
  // The first frame is predicted before any step can have been published: the source weights.
  const SensorData s0 = sensor_data(61);
  ASSERT_EQ(push(a, s0), COMAC_OK);
  ASSERT_EQ(comac_adapter_step(a), COMAC_OK) << comac_last_error(a);
  ASSERT_EQ(push(fresh, s0), COMAC_OK);
  ASSERT_EQ(comac_adapter_predict(fresh), COMAC_OK);
  const Readout first = read(a, s0.n);
  EXPECT_EQ(std::memcmp(first.fused.data(), read(fresh, s0.n).fused.data(), first.fused.size() * sizeof(float)), 0);
  for (uint64_t k = 62; k < 68; ++k) {
    ASSERT_EQ(push(a, sensor_data(k)), COMAC_OK);
    ASSERT_EQ(comac_adapter_step(a), COMAC_OK) << comac_last_error(a);
  }
  // The state saved while asynchronous waits for the step in progress; switching off too.
  const std::string state = dir_ + "/async_state.ckpt";
  ASSERT_EQ(comac_adapter_save_state(a, state.c_str()), COMAC_OK) << comac_last_error(a);
  ASSERT_EQ(comac_adapter_set_async(a, 0), COMAC_OK) << comac_last_error(a);
  comac_adapter* b = create("tent");
  ASSERT_EQ(comac_adapter_load_state(b, state.c_str()), COMAC_OK) << comac_last_error(b);
  const SensorData s = sensor_data(69);
  for (comac_adapter* x : {a, b, fresh}) {
    ASSERT_EQ(push(x, s), COMAC_OK);
    ASSERT_EQ(comac_adapter_predict(x), COMAC_OK);
  }
  const Readout ra = read(a, s.n), rb = read(b, s.n), rf = read(fresh, s.n);
  EXPECT_EQ(std::memcmp(ra.fused.data(), rb.fused.data(), ra.fused.size() * sizeof(float)), 0);
  EXPECT_NE(ra.fused, rf.fused);  // it did adapt in the background
  // Loading a state while asynchronous reaches the predicting copies.
  ASSERT_EQ(comac_adapter_set_async(fresh, 1), COMAC_OK);
  ASSERT_EQ(comac_adapter_load_state(fresh, state.c_str()), COMAC_OK) << comac_last_error(fresh);
  ASSERT_EQ(comac_adapter_predict(fresh), COMAC_OK) << comac_last_error(fresh);
  const Readout loaded = read(fresh, s.n);
  EXPECT_EQ(std::memcmp(loaded.fused.data(), rb.fused.data(), rb.fused.size() * sizeof(float)), 0);
  expect_error(comac_adapter_set_async(a, 2), COMAC_ERROR_INVALID_ARGUMENT, a, "on is neither 0 nor 1");
  for (comac_adapter* x : {a, b, fresh}) comac_adapter_destroy(x);
}

TEST_F(CApi, CreationErrorsNameTheProblem) {
  comac_adapter* a = reinterpret_cast<comac_adapter*>(1);
  const char* c = ckpt_.c_str();
  comac_status st = comac_adapter_create(c, "tent", nullptr, 1, nullptr);
  expect_error(st, COMAC_ERROR_INVALID_ARGUMENT, nullptr, "out is NULL");
  st = comac_adapter_create(nullptr, "tent", nullptr, 1, &a);
  expect_error(st, COMAC_ERROR_INVALID_ARGUMENT, nullptr, "checkpoint_path is NULL");
  EXPECT_EQ(a, nullptr);  // *out is cleared on failure
  st = comac_adapter_create(c, nullptr, nullptr, 1, &a);
  expect_error(st, COMAC_ERROR_INVALID_ARGUMENT, nullptr, "method is NULL");
  const std::string missing = dir_ + "/missing.ckpt";
  st = comac_adapter_create(missing.c_str(), "tent", nullptr, 1, &a);
  expect_error(st, COMAC_ERROR_IO, nullptr, missing);
  const std::string garbage = dir_ + "/garbage.ckpt";
  { std::ofstream(garbage) << "not a checkpoint"; }
  st = comac_adapter_create(garbage.c_str(), "tent", nullptr, 1, &a);
  expect_error(st, COMAC_ERROR_INVALID_ARGUMENT, nullptr, garbage);
  st = comac_adapter_create(c, "no_such_method", nullptr, 1, &a);
  expect_error(st, COMAC_ERROR_INVALID_ARGUMENT, nullptr, "no_such_method");
  st = comac_adapter_create(c, "tent", "tent.no_such_key=1", 1, &a);
  expect_error(st, COMAC_ERROR_INVALID_ARGUMENT, nullptr, "no_such_key");
  st = comac_adapter_create(c, "tent", "tent.lr", 1, &a);
  expect_error(st, COMAC_ERROR_INVALID_ARGUMENT, nullptr, "'tent.lr' is not key=value");
  st = comac_adapter_create(c, "tent", "cotta.lr=1", 1, &a);
  expect_error(st, COMAC_ERROR_INVALID_ARGUMENT, nullptr, "unknown prefix 'cotta'; a key starts with the method run: tent");
  st = comac_adapter_create(c, "tent", "{\"tent\": {\"lr\": }", 1, &a);
  expect_error(st, COMAC_ERROR_INVALID_ARGUMENT, nullptr, "settings");
  st = comac_adapter_create(c, "tent", "tent.lr=-1", 1, &a);
  expect_error(st, COMAC_ERROR_INVALID_ARGUMENT, nullptr, "lr");
  EXPECT_EQ(a, nullptr);
}

// The command line's two typos (comac adapt --set, tests/reliability/settings_up_front.sh) given
// to the C API: the same grammar and the same messages, and no adapter.
TEST_F(CApi, SettingsTyposAreRefusedWithTheKeysAllowedAndTheOneMeant) {
  struct Case {
    const char *method, *settings;
    std::vector<std::string> needles;
  };
  const Case cases[] = {
      {"comac", "comacc.lr=1", {"settings 'comacc.lr=1': unknown prefix 'comacc'", "(did you mean 'comac'?)"}},
      {"comac", "comac.lrr=1",
       {"settings 'comac.lrr=1': adapt.comac: unknown key 'lrr' (did you mean 'lr'?); the keys of adapt.comac: ",
        "p_rs"}},  // among the keys listed
      {"comac", "{\"comac\": {\"lrr\": 1}}", {"unknown key 'lrr' (did you mean 'lr'?)"}},  // the JSON form
      {"comac", "comac.p_rs=1.5", {"adapt.comac: p_rs 1.5 outside [0, 1]"}},
      {"comac", "comac.lr=fast", {"adapt.comac: key 'lr': expected a number, got a string"}},
      {"comacc", nullptr, {"unknown method 'comacc' (did you mean 'comac'?)"}},
  };
  for (const Case& c : cases) {
    comac_adapter* a = nullptr;
    const comac_status st = comac_adapter_create(ckpt_.c_str(), c.method, c.settings, 1, &a);
    for (const std::string& n : c.needles) expect_error(st, COMAC_ERROR_INVALID_ARGUMENT, nullptr, n);
    EXPECT_EQ(a, nullptr);
  }
  // Spaces around the key and the value, as on the command line.
  comac_adapter* a = create("tent", " tent.lr = 2e-5 ");
  ASSERT_NE(a, nullptr);
  comac_adapter_destroy(a);
}

TEST_F(CApi, CreationErrorsAreKeptPerThread) {
  comac_adapter* a = nullptr;
  EXPECT_EQ(comac_adapter_create(ckpt_.c_str(), "no_such_method", nullptr, 1, &a), COMAC_ERROR_INVALID_ARGUMENT);
  std::string other = "unset";
  std::thread([&] { other = comac_last_error(nullptr); }).join();
  EXPECT_EQ(other, "");  // another thread has had no failure
  EXPECT_NE(std::string(comac_last_error(nullptr)).find("no_such_method"), std::string::npos);
}

TEST_F(CApi, CallErrorsNameTheProblem) {
  comac_adapter* a = create("tent");
  const SensorData s = sensor_data(71);
  std::vector<int32_t> labels(s.n);
  std::vector<float> probs(s.n * kC);
  const float* pts = s.points.data();
  const float* img = s.image.data();

  // Out of order.
  expect_error(comac_adapter_step(a), COMAC_ERROR_STATE, a, "no frame pushed");
  expect_error(comac_adapter_labels(a, COMAC_MODALITY_FUSED, labels.data(), s.n), COMAC_ERROR_STATE, a,
               "no frame pushed");
  ASSERT_EQ(push(a, s), COMAC_OK);
  expect_error(comac_adapter_labels(a, COMAC_MODALITY_FUSED, labels.data(), s.n), COMAC_ERROR_STATE, a,
               "no prediction yet");

  // Bad frames.
  expect_error(comac_adapter_push_frame(a, nullptr, s.n, 4, img, kH, kW, kP, kTr), COMAC_ERROR_INVALID_ARGUMENT,
               a, "points is NULL");
  expect_error(comac_adapter_push_frame(a, pts, -1, 4, img, kH, kW, kP, kTr), COMAC_ERROR_INVALID_ARGUMENT, a,
               "n is negative");
  expect_error(comac_adapter_push_frame(a, pts, s.n, 3, img, kH, kW, kP, kTr), COMAC_ERROR_INVALID_ARGUMENT, a,
               "stride");
  expect_error(comac_adapter_push_frame(a, pts, s.n, 4, img, 0, kW, kP, kTr), COMAC_ERROR_INVALID_ARGUMENT, a,
               "h, w");
  expect_error(comac_adapter_push_frame(a, pts, s.n, 4, img, kH, kW, nullptr, kTr), COMAC_ERROR_INVALID_ARGUMENT,
               a, "P is NULL");
  expect_error(comac_adapter_push_frame(a, pts, s.n, 4, img, kH, kW, kP, nullptr), COMAC_ERROR_INVALID_ARGUMENT,
               a, "Tr is NULL");
  SensorData bad = s;
  bad.points[4 * 7 + 1] = NAN;
  expect_error(push(a, bad), COMAC_ERROR_INVALID_ARGUMENT, a, "point 7");
  bad = s;
  bad.points[4 * 9 + 3] = INFINITY;
  expect_error(push(a, bad), COMAC_ERROR_INVALID_ARGUMENT, a, "point 9 has a non-finite intensity");
  bad = s;
  bad.image[(2 * kW + 5) * 3 + 1] = 255.0f;
  expect_error(push(a, bad), COMAC_ERROR_INVALID_ARGUMENT, a, "pixel (2, 5) channel 1 is 255");
  float badP[12];
  std::copy(kP, kP + 12, badP);
  badP[6] = NAN;
  expect_error(comac_adapter_push_frame(a, pts, s.n, 4, img, kH, kW, badP, kTr), COMAC_ERROR_INVALID_ARGUMENT, a,
               "P: entry 1,2");
  // A failed push leaves no frame behind.
  expect_error(comac_adapter_step(a), COMAC_ERROR_STATE, a, "no frame pushed");

  // Bad reads.
  ASSERT_EQ(push(a, s), COMAC_OK);
  ASSERT_EQ(comac_adapter_step(a), COMAC_OK);
  expect_error(comac_adapter_labels(a, COMAC_MODALITY_FUSED, nullptr, s.n), COMAC_ERROR_INVALID_ARGUMENT, a,
               "out is NULL");
  expect_error(comac_adapter_labels(a, COMAC_MODALITY_FUSED, labels.data(), s.n - 1), COMAC_ERROR_INVALID_ARGUMENT,
               a, "n is " + std::to_string(s.n - 1) + " but the pushed frame has " + std::to_string(s.n));
  expect_error(comac_adapter_labels(a, 7, labels.data(), s.n),
               COMAC_ERROR_INVALID_ARGUMENT, a, "modality");
  expect_error(comac_adapter_probabilities(a, COMAC_MODALITY_3D, probs.data(), s.n, 10), COMAC_ERROR_INVALID_ARGUMENT,
               a, "classes is 10 but the model predicts 11");
  expect_error(comac_adapter_probabilities(a, COMAC_MODALITY_3D, probs.data(), s.n + 1, kC),
               COMAC_ERROR_INVALID_ARGUMENT, a, "n is");

  // State files.
  const std::string nodir = dir_ + "/no/such/dir/state.ckpt";
  expect_error(comac_adapter_save_state(a, nodir.c_str()), COMAC_ERROR_IO, a, nodir);
  expect_error(comac_adapter_save_state(a, nullptr), COMAC_ERROR_INVALID_ARGUMENT, a, "path is NULL");
  expect_error(comac_adapter_load_state(a, nodir.c_str()), COMAC_ERROR_IO, a, nodir);
  const std::string state = dir_ + "/tent.ckpt";
  ASSERT_EQ(comac_adapter_save_state(a, state.c_str()), COMAC_OK);
  comac_adapter* other = create("comac");
  expect_error(comac_adapter_load_state(other, state.c_str()), COMAC_ERROR_INVALID_ARGUMENT, other,
               state);
  comac_adapter_destroy(other);

  // A NULL adapter: the thread's message.
  expect_error(comac_adapter_step(nullptr), COMAC_ERROR_INVALID_ARGUMENT, nullptr, "adapter) is NULL");
  EXPECT_EQ(comac_adapter_num_classes(nullptr), 0);
  comac_adapter_destroy(nullptr);
  // A success clears the message.
  ASSERT_EQ(comac_adapter_predict(a), COMAC_OK);
  EXPECT_STREQ(comac_last_error(a), "");
  comac_adapter_destroy(a);
}

}  // namespace

// Latte (beyond the paper) needs the ego pose of every frame: through comac_adapter_set_pose
// its steps give the bits of the C++ method on the same frames with the same poses (the ego
// driving 0.4 m a frame along x and turning 2 degrees a frame); without one a step is an error
// naming the pose; a pose that is not a rigid transform is refused before it is kept.
TEST_F(CApi, LatteTakesTheEgoPoseOfEachFrame) {
  comac_adapter* a = create("latte");
  ASSERT_NE(a, nullptr);
  auto ref = methods::make_method("latte", source_, json::Value(), 5);
  for (int k = 0; k < 4; ++k) {
    const SensorData s = sensor_data(71 + k);
    std::vector<int64_t> in_view;
    data::Frame f = reference_frame(s, in_view);
    const double yaw = 2.0 * k * M_PI / 180.0;
    const double pose[16] = {std::cos(yaw), -std::sin(yaw), 0, 0.4 * k, std::sin(yaw), std::cos(yaw), 0, 0.1 * k,
                             0, 0, 1, 0, 0, 0, 0, 1};
    std::copy(pose, pose + 16, f.pose.begin());
    f.has_pose = true;
    f.index = k;
    ASSERT_EQ(push(a, s), COMAC_OK) << comac_last_error(a);
    ASSERT_EQ(comac_adapter_set_pose(a, pose), COMAC_OK) << comac_last_error(a);
    ASSERT_EQ(comac_adapter_step(a), COMAC_OK) << comac_last_error(a);
    const methods::FrameResult want = ref->step(f);
    const Readout got = read(a, s.n);
    expect_rows(got.p3d, want.prob3d, in_view, s.n, "3D");
    expect_rows(got.p2d, want.prob2d, in_view, s.n, "2D");
  }
  // A pushed frame without a pose: Latte's step names it.
  ASSERT_EQ(push(a, sensor_data(80)), COMAC_OK);
  expect_error(comac_adapter_step(a), COMAC_ERROR_INVALID_ARGUMENT, a, "has no ego pose");
  comac_adapter_destroy(a);

  comac_adapter* b = create("tent");
  const double identity[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  expect_error(comac_adapter_set_pose(b, identity), COMAC_ERROR_STATE, b, "no frame pushed");
  ASSERT_EQ(push(b, sensor_data(81)), COMAC_OK);
  expect_error(comac_adapter_set_pose(b, nullptr), COMAC_ERROR_INVALID_ARGUMENT, b, "pose");
  double bad[16];
  std::copy(identity, identity + 16, bad);
  bad[7] = NAN;
  expect_error(comac_adapter_set_pose(b, bad), COMAC_ERROR_INVALID_ARGUMENT, b, "non-finite");
  std::copy(identity, identity + 16, bad);
  bad[14] = 0.5;
  expect_error(comac_adapter_set_pose(b, bad), COMAC_ERROR_INVALID_ARGUMENT, b, "last row");
  std::copy(identity, identity + 16, bad);
  bad[0] = 2.0;  // a scale, not a rotation
  expect_error(comac_adapter_set_pose(b, bad), COMAC_ERROR_INVALID_ARGUMENT, b, "orthonormal");
  ASSERT_EQ(comac_adapter_set_pose(b, identity), COMAC_OK) << comac_last_error(b);
  ASSERT_EQ(comac_adapter_step(b), COMAC_OK) << comac_last_error(b);  // other methods ignore it
  comac_adapter_destroy(b);
}
