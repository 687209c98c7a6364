// Logistic regression (logreg and ohnbar): a separable rule, closed-form checks, round trips.
#include "baselines/logistic.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "eval/metrics.h"
#include "toy_data.h"

namespace toi::baselines {
namespace {

using test::add_row;
using test::empty_table;

TEST(Logistic, LearnsASeparableRule) {
  const FeatureTable train = test::threshold_table(200, 1),
                     held_out = test::threshold_table(100, 2);
  auto m = make_logreg_model(BaselineConfig{});
  m->fit(train);
  const auto s = m->score(held_out);
  ASSERT_EQ(s.size(), 100u);
  EXPECT_TRUE(test::separates(s, held_out.labels));
  EXPECT_DOUBLE_EQ(eval::average_precision(s, held_out.labels), 1.0);
  for (double v : s) EXPECT_TRUE(v > 0 && v < 1);
}

TEST(Logistic, SampleWeightsEqualDuplicatedRows) {
  const auto pair = test::weighted_pair(150, 4);
  auto weighted = make_logreg_model(BaselineConfig{}), doubled = make_logreg_model(BaselineConfig{});
  weighted->fit(pair.weighted);
  doubled->fit(pair.doubled);
  auto unweighted_table = pair.weighted;
  unweighted_table.weights.clear();
  auto unweighted = make_logreg_model(BaselineConfig{});
  unweighted->fit(unweighted_table);
  // Standardisation is unweighted, so compare the scores, not the coefficients, on rows whose
  // scaling both fits share: the weighted table's own rows (duplicates leave mean and sd close).
  const auto a = weighted->score(pair.weighted), b = unweighted->score(pair.weighted);
  double moved = 0;
  for (size_t i = 0; i < a.size(); ++i) moved = std::max(moved, std::abs(a[i] - b[i]));
  EXPECT_GT(moved, 1e-4);  // the weights matter
  const auto c = doubled->score(pair.weighted);
  for (size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], c[i], 0.02) << i;
}

TEST(Logistic, MeanPredictionEqualsTheBaseRate) {
  // At the optimum dF/db = C sum (p_i - y_i) = 0 (the intercept is not regularised).
  const FeatureTable train = test::threshold_table(150, 3);
  LogisticModel m("logreg", "box", LogisticModel::Scaling::kStandard, BaselineConfig{});
  m.fit(train);
  const auto s = m.score(train);
  double sum_p = 0, sum_y = 0;
  for (size_t i = 0; i < s.size(); ++i) sum_p += s[i], sum_y += train.labels[i];
  EXPECT_NEAR(sum_p, sum_y, 1e-8);
  EXPECT_LT(m.iterations(), 100);
}

// 1-D, symmetric: at x = +1, a positives and b negatives; at x = -1, b positives and a
// negatives. Standardised x is x itself (mean 0, population std 1); every other column is
// constant. Then the intercept is 0, the other weights 0, and w solves
//   dF/dw = 2 C [(a + b) sigmoid(w) - a] + w = 0.
FeatureTable symmetric_table(int a, int b) {
  FeatureTable t = empty_table();
  for (int sign : {1, -1})
    for (int i = 0; i < a + b; ++i)
      add_row(t, {{"cx", static_cast<float>(sign)}, {"age", 1.f}}, (i < a) == (sign > 0) ? 1 : 0);
  return t;
}

TEST(Logistic, SymmetricDataMatchTheClosedForm) {
  const int a = 3, b = 1;
  for (double c : {0.1, 1.0, 1e6}) {
    BaselineConfig config;
    config.logreg_c = c;
    LogisticModel m("logreg", "box", LogisticModel::Scaling::kStandard, config);
    m.fit(symmetric_table(a, b));
    EXPECT_NEAR(m.intercept(), 0.0, 1e-10) << c;
    const double w = m.weights()[0];  // cx is column 0
    const double sig = 1.0 / (1.0 + std::exp(-w));
    EXPECT_NEAR(2 * c * ((a + b) * sig - a) + w, 0.0, 1e-8) << c;
    for (size_t j = 1; j < m.weights().size(); ++j) EXPECT_EQ(m.weights()[j], 0.0) << j;
    if (c == 1e6) {
      EXPECT_NEAR(sig, 0.75, 1e-5);  // nearly unregularised: the empirical rate
    }
  }
}

TEST(Logistic, SaveLoadGivesIdenticalScores) {
  const FeatureTable train = test::threshold_table(120, 4), x = test::threshold_table(50, 5);
  auto m = make_logreg_model(BaselineConfig{});
  m->fit(train);
  auto loaded = make_logreg_model(BaselineConfig{});
  loaded->load(nlohmann::json::parse(m->save().dump()));
  EXPECT_EQ(loaded->score(x), m->score(x));
}

// Ohn-Bar attribute model: clips whose important objects are the tall ones.
std::vector<data::Clip> tall_is_important_clips(int n) {
  std::vector<data::Clip> clips;
  test::ToyRandom r(7);
  for (int c = 0; c < n; ++c) {
    data::Clip clip;
    clip.drive_id = "0001";
    clip.yaw_rate_deg_s = 4 * r.next() - 2;
    for (int o = 0; o < 3; ++o) {
      const float h = 20 + 200 * r.next(), x = 1000 * r.next(), y = 100 + 50 * r.next();
      std::vector<data::Box> boxes;
      for (int t = 0; t < 4; ++t) boxes.push_back({x + 2 * t, y, x + 2 * t + 0.6f * h, y + h});
      clip.objects.push_back(
          test::track(o, boxes, {true, r.next() > 0.5f, true, true}, h > 120 ? 1 : 0));
    }
    clips.push_back(clip);
  }
  return clips;
}

TEST(OhnBar, LearnsTallIsImportantAndRoundTrips) {
  BaselineConfig config;
  config.ohnbar_window = 3;
  config.logreg_c = 100;
  const auto clips = tall_is_important_clips(60);
  std::vector<const data::Clip*> train, test;
  for (size_t i = 0; i < clips.size(); ++i) (i < 40 ? train : test).push_back(&clips[i]);
  const FeatureTable t = feature_table(train, nullptr, "ohnbar", config);
  const FeatureTable x = feature_table(test, nullptr, "ohnbar", config);
  auto m = make_box_model("ohnbar", config);
  EXPECT_EQ(m->feature_set(), "ohnbar");
  m->fit(t);
  EXPECT_GT(eval::average_precision(m->score(x), x.labels), 0.95);
  const nlohmann::json state = nlohmann::json::parse(m->save().dump());
  EXPECT_EQ(state.at("scaling"), "min_max");
  auto loaded = make_box_model("ohnbar", config);
  loaded->load(state);
  EXPECT_EQ(loaded->score(x), m->score(x));
  // A model of another window reads other columns: its state does not load.
  BaselineConfig other = config;
  other.ohnbar_window = 4;
  EXPECT_THROW(make_box_model("ohnbar", other)->load(state), Error);
}

TEST(OhnBar, MinMaxScalesTrainingColumnsToTheUnitInterval) {
  FeatureTable t = empty_table();
  add_row(t, {{"cx", 2.f}, {"h", 5.f}}, 0);
  add_row(t, {{"cx", 4.f}, {"h", 5.f}}, 1);
  add_row(t, {{"cx", 3.f}, {"h", 5.f}}, 1);
  const auto s = detail::Scaler::min_max(t);
  const auto z = s.apply(t);
  EXPECT_DOUBLE_EQ(z[0 * t.cols()], 0.0);
  EXPECT_DOUBLE_EQ(z[1 * t.cols()], 1.0);
  EXPECT_DOUBLE_EQ(z[2 * t.cols()], 0.5);
  EXPECT_DOUBLE_EQ(z[3], 0.0);  // h: constant (max = min): shifted to 0, not divided by 0
}

}  // namespace
}  // namespace toi::baselines
