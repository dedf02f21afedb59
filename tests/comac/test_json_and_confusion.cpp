#include <gtest/gtest.h>

#include <cmath>

#include "comac/eval/confusion.h"
#include "comac/eval/segment_eval.h"
#include "comac/util/json.h"
#include "tensor/error.h"

using namespace comac;

TEST(Json, RoundTripAndErrorsNameLineAndColumn) {
  json::Value v = json::parse(R"({"a": [1, 2.5, -3e2], "b": {"c": "x\ny", "d": true}, "e": null} // comment)");
  EXPECT_EQ(v.at("a")[2].as_number(), -300.0);
  EXPECT_EQ(v.at("b").at("c").as_string(), "x\ny");
  json::Value w = json::parse(v.dump());
  EXPECT_EQ(w.dump(), v.dump());
  try {
    json::parse("{\n  \"a\": 1,\n  \"b\" 2\n}", "cfg.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cfg.json:3:7"), std::string::npos) << e.what();
  }
  EXPECT_THROW(json::parse("[1, 2"), Error);
  EXPECT_THROW(json::parse("{\"a\": 1, \"a\": 2}"), Error);
  EXPECT_THROW(json::parse("1 2"), Error);
}

TEST(Json, ConfigReaderRejectsUnknownKeysAndWrongTypes) {
  json::Value v = json::parse(R"({"lr": 0.001, "steps": 10, "name": "x", "typo_key": 1})");
  json::ConfigReader r(v, "preset.json");
  EXPECT_DOUBLE_EQ(r.number("lr", 1.0), 0.001);
  EXPECT_EQ(r.integer("steps", 0), 10);
  EXPECT_EQ(r.integer("missing", 7), 7);
  try {
    r.integer("name");
    FAIL();
  } catch (const Error& e) {
    std::string m = e.what();
    EXPECT_NE(m.find("preset.json"), std::string::npos) << m;
    EXPECT_NE(m.find("'name'"), std::string::npos) << m;
  }
  try {
    r.finish();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown key 'typo_key'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(r.number("absent"), Error);
}

TEST(Confusion, HandComputedIoU) {
  // labels 0 0 1 1 2 ignore; preds 0 1 1 1 0 2
  int32_t label[6] = {0, 0, 1, 1, 2, eval::kIgnore}, pred[6] = {0, 1, 1, 1, 0, 2};
  eval::Confusion c(4);
  c.add(pred, label, 6);
  EXPECT_EQ(c.total(), 5);
  EXPECT_DOUBLE_EQ(c.iou(0), 1.0 / 3.0);  // tp 1, fn 1, fp 1
  EXPECT_DOUBLE_EQ(c.iou(1), 2.0 / 3.0);  // tp 2, fp 1
  EXPECT_DOUBLE_EQ(c.iou(2), 0.0);        // tp 0, fn 1
  EXPECT_TRUE(std::isnan(c.iou(3)));
  EXPECT_DOUBLE_EQ(c.miou(eval::EmptyClass::Zero), (1.0 / 3 + 2.0 / 3 + 0) / 4);
  EXPECT_DOUBLE_EQ(c.miou(eval::EmptyClass::Skip), (1.0 / 3 + 2.0 / 3 + 0) / 3);
  int32_t bad[1] = {7}, ok[1] = {0};
  EXPECT_THROW(c.add(ok, bad, 1), Error);
  EXPECT_THROW(c.add(bad, ok, 1), Error);
}

// A sequence without images (labels-only scans) scores no 2D: the table says n/a, the JSON
// null, and xM is the 3D prediction; a sequence with both is averaged only where 2D exists.
TEST(SegmentEval, AModalityWithoutInputIsNotApplicableNotZero) {
  using namespace comac::eval;
  const int64_t n = 4, C = data::kNumClasses;
  IntTensor labels = IntTensor::empty({n});
  Tensor p3 = Tensor::zeros({n, C}), p2 = Tensor::zeros({n, C});
  for (int64_t i = 0; i < n; ++i) {
    labels[i] = static_cast<int32_t>(i % 2);
    p3[i * C + (i % 2)] = 1.0f;  // 3D right everywhere
    p2[i * C + 0] = 1.0f;        // 2D says class 0 everywhere
  }
  std::vector<SequenceScores> seqs(2);
  seqs[0].name = "scans";
  score_frame(seqs[0].scores, Tensor(), p3, labels);
  seqs[1].name = "camera";
  score_frame(seqs[1].scores, p2, p3, labels);
  const std::string md = miou_table_markdown(seqs);
  // 2D on "camera": class 0 IoU 2/4, class 1 IoU 0, the other classes empty (zero, as xMUDA).
  const double miou2 = 100.0 * seqs[1].scores.c2d.miou();
  char want[64];
  std::snprintf(want, sizeof want, "| 2D | n/a | %.1f | %.1f |", miou2, miou2);
  EXPECT_NE(md.find(want), std::string::npos) << md;
  EXPECT_NE(md.find("| 3D |"), std::string::npos);
  json::Value v = scores_json(seqs, data::s2s_classes());
  EXPECT_TRUE(v.at("sequences")[0].at("2d").at("miou").is_null());
  EXPECT_NEAR(v.at("sequences")[1].at("2d").at("miou").as_number(), miou2, 1e-9);
  EXPECT_NEAR(v.at("average_miou").at("2d").as_number(), miou2, 1e-9) << "averaged over the sequence that had 2D";
  EXPECT_NEAR(v.at("sequences")[0].at("xm").at("miou").as_number(), v.at("sequences")[0].at("3d").at("miou").as_number(),
              1e-12);
  EXPECT_TRUE(v.at("average_miou").at("pseudo_label").is_null()) << "no pseudo-labels were scored";
}
