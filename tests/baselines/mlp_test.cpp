// The MLP: fits an XOR-like rule, is deterministic for a seed, round-trips its state.
#include "baselines/mlp.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "toy_data.h"

namespace toi::baselines {
namespace {

using test::add_row;

// 64 rows on an 8 x 8 grid of (cx, cy) in [-1, 1] (no point on an axis); label = XOR of the
// signs. No linear model gets more than 3/4 of them right.
FeatureTable xor_table() {
  FeatureTable t = test::empty_table();
  for (int i = 0; i < 8; ++i)
    for (int j = 0; j < 8; ++j) {
      const float x = -0.875f + 0.25f * i, y = -0.875f + 0.25f * j;
      add_row(t, {{"cx", x}, {"cy", y}}, (x > 0) != (y > 0) ? 1 : 0);
    }
  return t;
}

BaselineConfig small_mlp(int seed) {
  BaselineConfig c;
  c.mlp_hidden = 16;
  c.mlp_layers = 2;
  c.mlp_lr = 1e-2;
  c.mlp_weight_decay = 0;
  c.mlp_epochs = 400;
  c.mlp_batch = 16;
  c.seed = seed;
  return c;
}

double accuracy(const std::vector<double>& scores, const std::vector<int>& labels) {
  int right = 0;
  for (size_t i = 0; i < scores.size(); ++i) right += (scores[i] >= 0.5) == (labels[i] == 1);
  return static_cast<double>(right) / static_cast<double>(scores.size());
}

TEST(Mlp, FitsAnXorRule) {
  const FeatureTable t = xor_table();
  MlpModel m(small_mlp(0));
  m.fit(t);
  EXPECT_DOUBLE_EQ(accuracy(m.score(t), t.labels), 1.0);
}

TEST(Mlp, DeterministicForASeed) {
  const FeatureTable t = xor_table();
  MlpModel a(small_mlp(3)), b(small_mlp(3)), c(small_mlp(4));
  a.fit(t);
  b.fit(t);
  c.fit(t);
  EXPECT_EQ(a.score(t), b.score(t));
  EXPECT_NE(a.score(t), c.score(t));
}

TEST(Mlp, SaveLoadGivesIdenticalScores) {
  const FeatureTable t = xor_table();
  MlpModel m(small_mlp(1));
  m.fit(t);
  MlpModel loaded(BaselineConfig{});  // the state, not the config, sets the layer sizes
  loaded.load(nlohmann::json::parse(m.save().dump()));
  EXPECT_EQ(loaded.score(t), m.score(t));
}

TEST(Mlp, NoHiddenLayerIsLogisticRegression) {
  BaselineConfig c = small_mlp(0);
  c.mlp_layers = 0;
  MlpModel m(c);
  const FeatureTable t = test::threshold_table(100, 9);
  m.fit(t);
  EXPECT_TRUE(test::separates(m.score(t), t.labels));
  EXPECT_EQ(m.save().at("layers").size(), 1u);
}

TEST(Mlp, RejectsAMalformedState) {
  MlpModel m(small_mlp(0));
  m.fit(xor_table());
  auto state = m.save();
  state["layers"][0]["w"].erase(0);
  MlpModel loaded(BaselineConfig{});
  EXPECT_THROW(loaded.load(state), Error);
  state = m.save();
  state.erase("scaler");
  EXPECT_THROW(loaded.load(state), Error);
  EXPECT_THROW(loaded.score(xor_table()), Error);  // nothing was loaded
}

}  // namespace
}  // namespace toi::baselines
