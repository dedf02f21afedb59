#include <gtest/gtest.h>

#include <cmath>

#include "autograd/ops/softmax.h"
#include "autograd/tape.h"
#include "comac/models/source_model.h"
#include "comac/train/pretrain.h"
#include "tests/comac/needs_simulator.h"
#include "tests/comac/method_fixtures.h"
#include "tests/support/test_support.h"

using namespace comac;

TEST(Net3D, ShapesGradientsAndEmptyCloud) {
  models::SourceModel m = test::tiny_source(1);
  Rng rng(2);
  data::Frame f = test::random_frame(rng, 200);
  m.net3d->set_norm_mode(ag::NormMode::Train);
  models::NetOutput o = m.net3d->forward(f.points);
  EXPECT_EQ(o.features.shape(), Shape({200, 4}));
  EXPECT_EQ(o.logits.shape(), Shape({200, 11}));
  ag::tape().backward(ag::cross_entropy(o.logits, f.labels));
  for (auto& np : m.net3d->named_parameters()) {
    ASSERT_TRUE(np.param->has_grad()) << np.name;
    double s = 0;
    for (int64_t i = 0; i < np.param->grad().numel(); ++i) s += std::fabs(np.param->grad()[i]);
    EXPECT_GT(s, 0.0) << np.name;
  }
  models::NetOutput e = m.net3d->forward(Tensor::empty({0, 4}));
  EXPECT_EQ(e.logits.shape(), Shape({0, 11}));
}

TEST(SourceModel, CheckpointRoundTripWithStatistics) {
  models::SourceModel m = test::tiny_source(3);
  std::string dir = test::temp_dir("srcmodel");
  m.validation = json::parse(R"({"2d": 1.5, "3d": 2.5, "xm": 3.5})");
  m.save(dir + "/s.ckpt");
  models::Preset p = test::tiny_preset();
  models::SourceModel r = models::SourceModel::load(dir + "/s.ckpt", &p);
  auto a = m.net2d->named_parameters(), b = r.net2d->named_parameters();
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(test::bitwise_equal(a[i].param->value(), b[i].param->value()));
  auto c = m.net3d->named_buffers(), d = r.net3d->named_buffers();
  for (size_t i = 0; i < c.size(); ++i) EXPECT_TRUE(test::bitwise_equal(*c[i].tensor, *d[i].tensor));
  EXPECT_TRUE(test::bitwise_equal(m.stats2d.mean, r.stats2d.mean));
  EXPECT_TRUE(test::bitwise_equal(m.stats3d.stddev, r.stats3d.stddev));
  EXPECT_EQ(r.stats3d.count[0], m.stats3d.count[0]);
  EXPECT_EQ(r.validation.at("xm").as_number(), 3.5);
}

TEST(SourceModel, LoadingWithAnotherPresetNamesTheDifferences) {
  models::SourceModel m = test::tiny_source(4);
  std::string dir = test::temp_dir("srcmodel-mismatch");
  m.save(dir + "/s.ckpt");
  models::Preset other = test::tiny_preset();
  other.net3d.scn.m = 6;
  other.net2d.unet.widths[0] = 8;
  try {
    models::SourceModel::load(dir + "/s.ckpt", &other);
    FAIL() << "no error";
  } catch (const Error& e) {
    std::string s = e.what();
    EXPECT_NE(s.find("s.ckpt"), std::string::npos) << s;
    EXPECT_NE(s.find("net3d.m: 4 vs 6"), std::string::npos) << s;
    EXPECT_NE(s.find("net2d.widths"), std::string::npos) << s;
  }
}

TEST(Pretrain, LossFallsOnATinySourceStreamAndWritesAUsableCheckpoint) {
  COMAC_SKIP_WITHOUT_SIMULATOR();
  json::Value doc = json::parse(R"({
    "name": "tiny-pretrain", "classes": "s2s",
    "source_camera": [160, 48],
    "net2d": {"widths": [4, 8, 8, 8], "blocks": [1, 1, 1, 1], "dropout": 0.0},
    "net3d": {"m": 4, "levels": 3, "scale": 4},
    "pretrain": {"iterations": 40, "batch": 1, "lr": 0.01, "decay_at": [0.9],
                 "source_frames_per_sequence": 4, "val_frames_per_sequence": 2, "crop": [120, 40],
                 "source_sequences": 2, "val_sequences": 1,
                 "checkpoint_every": 0}
  })");
  models::Preset p = models::parse_preset(doc, "tiny-pretrain");
  std::string dir = test::temp_dir("pretrain");
  train::PretrainOptions opt;
  opt.out_dir = dir;
  opt.shuffle_buffer = 4;
  double first2 = -1, first3 = -1, last2 = 0, last3 = 0;
  opt.progress = [&](const train::PretrainProgress& pr) {
    if (first2 < 0) {
      first2 = pr.loss2d;
      first3 = pr.loss3d;
    }
    last2 = pr.loss2d;
    last3 = pr.loss3d;
  };
  train::PretrainResult r = train::pretrain(p, opt);
  EXPECT_LT(last2, 0.9 * first2);
  EXPECT_LT(last3, 0.9 * first3);
  models::SourceModel back = models::SourceModel::load(dir + "/source.ckpt", &p);
  EXPECT_TRUE(back.stats2d.defined() && back.stats3d.defined());
  int64_t seen = 0;
  for (int64_t k = 0; k < 11; ++k) seen += back.stats3d.count[k] > 0;
  EXPECT_GE(seen, 3) << "source statistics saw too few classes";
  EXPECT_TRUE(back.validation.is_object());
}
