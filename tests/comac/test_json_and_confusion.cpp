#include <gtest/gtest.h>

#include <cmath>

#include "comac/eval/confusion.h"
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
