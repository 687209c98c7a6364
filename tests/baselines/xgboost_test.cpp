// XGBoost through its C API: a threshold rule, bit-identical save -> JSON -> load, errors.
#include <gtest/gtest.h>

#include "baselines/xgboost_model.h"
#include "core/error.h"
#include "eval/metrics.h"
#include "toy_data.h"

namespace toi::baselines {
namespace {

BaselineConfig small_xgb() {
  BaselineConfig c;
  c.xgb_trees = 30;
  c.xgb_depth = 2;
  c.xgb_eta = 0.3;
  c.threads = 1;
  return c;
}

TEST(Xgboost, LearnsAThresholdOnOneFeature) {
  const FeatureTable train = test::threshold_table(300, 11), x = test::threshold_table(100, 12);
  XgboostModel m(small_xgb());
  m.fit(train);
  const auto s = m.score(x);
  ASSERT_EQ(s.size(), 100u);
  EXPECT_GT(eval::average_precision(s, x.labels), 0.99);
  EXPECT_GT(eval::compute_metrics(s, x.labels, 0.5).accuracy, 0.95);
  for (double v : s) EXPECT_TRUE(v > 0 && v < 1);
}

TEST(Xgboost, SampleWeightsEqualDuplicatedRows) {
  BaselineConfig config = small_xgb();
  config.xgb_depth = 3;
  config.xgb_subsample = 1.0;  // row sampling would draw from 200 rows on one side, 267 on the other
  const auto pair = test::weighted_pair(200, 6);
  XgboostModel weighted(config), doubled(config), plain(config);
  weighted.fit(pair.weighted);
  doubled.fit(pair.doubled);
  auto unweighted = pair.weighted;
  unweighted.weights.clear();
  plain.fit(unweighted);
  const auto a = weighted.score(pair.weighted), b = doubled.score(pair.weighted), c = plain.score(pair.weighted);
  double same = 0, moved = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    same = std::max(same, std::abs(a[i] - b[i]));
    moved = std::max(moved, std::abs(a[i] - c[i]));
  }
  EXPECT_LT(same, 1e-5);
  EXPECT_GT(moved, 1e-3);
}

TEST(Xgboost, SaveJsonLoadReproducesTheScoresExactly) {
  BaselineConfig config = small_xgb();
  config.xgb_subsample = 0.8;
  config.seed = 5;
  const FeatureTable train = test::threshold_table(300, 13), x = test::threshold_table(200, 14);
  XgboostModel m(config);
  m.fit(train);
  const nlohmann::json state = nlohmann::json::parse(m.save().dump());
  EXPECT_EQ(state.at("kind"), "xgboost");
  EXPECT_TRUE(state.at("model_json").is_string());
  EXPECT_NO_THROW(nlohmann::json::parse(state.at("model_json").get<std::string>()));
  XgboostModel loaded(config);
  loaded.load(state);
  EXPECT_EQ(loaded.score(x), m.score(x));
  EXPECT_EQ(loaded.save().at("model_json"), state.at("model_json"));
}

TEST(Xgboost, SameSeedSameModel) {
  BaselineConfig config = small_xgb();
  config.xgb_subsample = 0.5;
  const FeatureTable train = test::threshold_table(200, 15);
  XgboostModel a(config), b(config);
  a.fit(train);
  b.fit(train);
  EXPECT_EQ(a.score(train), b.score(train));
}

TEST(Xgboost, ErrorsCarryXgboostsMessage) {
  XgboostModel m(small_xgb());
  EXPECT_THROW(m.score(test::threshold_table(3, 1)), Error);  // not fitted
  EXPECT_THROW(m.save(), Error);
  m.fit(test::threshold_table(50, 16));
  nlohmann::json state = m.save();
  state["model_json"] = "{not json";
  try {
    XgboostModel(small_xgb()).load(state);
    FAIL() << "expected toi::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("XGBoosterLoadModelFromBuffer failed"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace toi::baselines
